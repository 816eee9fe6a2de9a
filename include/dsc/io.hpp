#pragma once
// Readers for the LiDAR formats and the KITTI ground truth. Every reader throws dsc::Error
// naming the file and what is wrong (missing, truncated, size not a multiple of the record,
// malformed line, ...). Non-finite points (NaN/inf in x, y or z) are dropped, not fatal. An
// empty scan file (0 bytes) is a valid scan of 0 points. Writers are atomic (AtomicFile); text
// is written in shortest round-trip form, so poses/times read back bit-exactly.
// Formats, choices and error messages: docs/io.md.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dsc/frame_source.hpp"
#include "dsc/point_cloud.hpp"
#include "dsc/trajectory.hpp"

namespace dsc::io {

namespace fs = std::filesystem;

// KITTI velodyne .bin: float32 x y z intensity.
PointCloud read_kitti_bin(const fs::path& path);
void write_kitti_bin(const fs::path& path, const PointCloud& cloud);  // atomic

// Plain float32 records of `fields` floats (>= 3): x y z [intensity [...]]; nuScenes has 5,
// Ouster files of Newer College 3 (intensity 0).
PointCloud read_float_bin(const fs::path& path, int fields);

// NCLT velodyne_sync .bin: uint16 x y z (scale 0.005, offset -100 m), uint8 intensity, uint8 laser.
PointCloud read_nclt_bin(const fs::path& path);

// PCD v0.7, DATA ascii or binary (not binary_compressed), fields x y z [intensity] of any
// order; honours POINTS (organised clouds: WIDTH x HEIGHT, NaN points dropped) and ignores
// trailing bytes after the points.
PointCloud read_pcd(const fs::path& path);

// By file name: .pcd -> read_pcd, .pcd.bin -> nuScenes (5 floats), .bin -> KITTI. Other layouts
// (NCLT, 3-field Ouster) need their explicit reader: their sizes are also multiples of 16 bytes.
PointCloud read_cloud(const fs::path& path);

// SemanticKITTI .label: uint32 per point (low 16 bits class, high 16 bits instance).
std::vector<std::uint32_t> read_labels(const fs::path& path);
// Writes `labels` (raw classes, PointCloud::labels) as a .label file with instance 0 (atomic).
void write_labels(const fs::path& path, const std::vector<std::uint16_t>& labels);
// A KITTI .bin scan with its .label file: PointCloud::labels = the low 16 bits of each record.
// The label count must equal the scan's record count (an error naming the label file and both
// counts otherwise); non-finite points are dropped together with their labels.
PointCloud read_labelled_kitti_bin(const fs::path& bin, const fs::path& label);

// KITTI ground truth.
std::vector<Eigen::Matrix4d> read_poses(const fs::path& path);  // 12 values a line
std::vector<double> read_times(const fs::path& path);           // one value a line
Eigen::Matrix4d read_calib_tr(const fs::path& path);            // the "Tr:" line, 3x4 -> 4x4
void write_poses(const fs::path& path, const std::vector<Eigen::Matrix4d>& poses);  // atomic
void write_times(const fs::path& path, const std::vector<double>& times);          // atomic
void write_calib_tr(const fs::path& path, const Eigen::Matrix4d& Tr);              // atomic

// poses.txt + times.txt (+ calib.txt when present, identity otherwise) of a sequence folder.
// Both poses.txt and times.txt are required; throws when their counts disagree.
Trajectory read_trajectory(const fs::path& sequence_dir);

// Options of KittiSequence.
struct KittiSequenceOptions {
  // false (default): velodyne/ must hold exactly frames 000000.bin .. (N-1) with N = the number
  // of poses (a gap or a count mismatch is an error naming both counts). This is what a real
  // KITTI folder looks like, and it catches half-copied sequences.
  // true: the sequence exposes only the frames present (any subset of the poses, e.g. the 11
  // scans kept of KITTI 00), with the matching subset of poses and times; frame_index(i) gives
  // the original KITTI index of local frame i.
  bool allow_sparse = false;
};

// A KITTI-layout sequence: DIR/velodyne/%06d.bin, DIR/poses.txt, DIR/times.txt, DIR/calib.txt,
// and DIR/labels/%06d.label where present (SemanticKITTI; frame() then fills PointCloud::labels).
// Accepts DIR or DIR/velodyne (a folder holding the .bin files directly is taken as its own
// scan folder). Frame files are named by their index in decimal digits (KITTI: %06d.bin); other
// files are ignored. Frames must be 000000.bin .. contiguous; their count must match poses.txt
// (a mismatch is an error naming both counts) unless options.allow_sparse. Without poses.txt
// (a user's raw scans) the trajectory is empty and only frame() works. With poses.txt, times.txt
// is required too (see read_trajectory).
class KittiSequence : public FrameSource {
 public:
  explicit KittiSequence(const fs::path& dir, const KittiSequenceOptions& options = {});

  std::string name() const override { return name_; }
  std::size_t size() const override { return frames_.size(); }
  // read_kitti_bin(frame_path(i)), or read_labelled_kitti_bin with DIR/labels/<same stem>.label
  // where that file exists.
  PointCloud frame(std::size_t i) const override;
  const Trajectory& trajectory() const override { return trajectory_; }

  const fs::path& frame_path(std::size_t i) const { return frames_.at(i); }
  // DIR/labels/<stem of frame_path(i)>.label, whether or not it exists.
  fs::path label_path(std::size_t i) const;
  // Original KITTI index of local frame i (the number in its file name); equals i unless sparse.
  std::size_t frame_index(std::size_t i) const { return indices_.at(i); }
  bool sparse() const noexcept { return sparse_; }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
  std::string name_;
  std::vector<fs::path> frames_;
  std::vector<std::size_t> indices_;
  bool sparse_ = false;
  Trajectory trajectory_;
};

}  // namespace dsc::io
