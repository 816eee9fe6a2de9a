#pragma once
// Sequence sources: every recording dsc reads, as a FrameSource. One entry point, open_input(),
// detects the kind from the path (or takes InputOptions::format) and opens
//   kitti   a KITTI-layout folder (velodyne/%06d.bin, poses.txt, times.txt, calib.txt)
//   folder  a folder of scans (*.bin KITTI float32, *.pcd, *.ply) in natural name order
//   file    one scan file (a sequence of one frame)
//   rosbag  a ROS 1 bag (format 2.0; raw, bz2 or lz4 chunks), sensor_msgs/PointCloud2
//   ros2    a ROS 2 bag: a folder with metadata.yaml and .db3 files, or one .db3 (sqlite3, CDR)
//   mcap    an .mcap file (or a ROS 2 bag folder whose storage is mcap)
//   mulran  a MulRan sequence folder (Ouster/*.bin + global_pose.csv)
//   nclt    an NCLT sequence folder (velodyne_sync/*.bin + groundtruth_*.csv)
// Frames are read one at a time, on demand (a bag is never loaded whole), and frame(i) is
// thread-safe. The simulator adapter and the concatenation of sources live here too, so the
// online tool and the evaluation open data the same way. Formats and choices: docs/io.md.
//
//   dsc::sources::InputOptions opt;  opt.poses = "gt.txt";  opt.poses_format = "tum";
//   auto in = dsc::sources::open_input("drive.bag", opt);   // OpenedSource
//   for (std::size_t i = 0; i < in.source->size(); ++i) use(in.source->frame(i));
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "dsc/frame_source.hpp"

namespace dsc::sources {

namespace fs = std::filesystem;

// The data folder, dsc::data_dir(): $DSC_DATA, else share/dsc/data of the install prefix or build
// tree (dsc/resources.hpp). Default --pairs-root is <it>/kitti/ssc_pairs, default --sim-root
// <it>/kitti/sequences: the KITTI odometry ground truth and SSC's lists that ship with dsc.
fs::path default_shared_data();
// The data that ships with dsc, dsc::shipped_data_dir() (whatever DSC_DATA says): the built-in
// trajectories demo and val-city are found there.
fs::path builtin_data();

// A topic of a bag, for `dsc info`.
struct TopicInfo {
  std::string name;
  std::string type;  // "sensor_msgs/PointCloud2", "sensor_msgs/msg/PointCloud2", ...
  std::size_t messages = 0;
};

// What a reader found besides the frames (`dsc info`).
struct InputInfo {
  std::string kind;                 // one of input_formats()
  fs::path path;
  std::string topic;                // bags: the PointCloud2 topic read
  std::vector<TopicInfo> topics;    // bags: every topic
  std::vector<std::string> fields;  // point fields of the first frame's file or message
  std::string poses;                // where the ground truth came from ("" = none)
  std::string times;                // where the timestamps came from
};

struct OpenedSource {
  std::shared_ptr<const FrameSource> source;
  std::string id;     // descriptor-cache name (kind, label and a hash of what identifies the data)
  std::string label;  // "00": the table column and the pair-list name
  // Original frame index of local frame i where the source is a sparse subset (KITTI folders
  // holding only some scans); empty = identity.
  std::vector<std::size_t> original_index;
  InputInfo info;
};

// The kinds open_input knows, in the order detection tries them.
const std::vector<std::string>& input_formats();
// The kind of PATH: by extension for files (.bag, .db3, .mcap, .bin/.pcd/.ply), by content for
// folders (metadata.yaml; Ouster/ + global_pose.csv; velodyne_sync/; velodyne/ or poses.txt or a
// folder named velodyne; else a folder of scans). Throws dsc::Error naming PATH when nothing fits.
std::string detect_format(const fs::path& path);

struct InputOptions {
  std::string format;          // "" = detect_format(path)
  std::string topic;           // bags: "" = the only sensor_msgs/PointCloud2 topic
  bool allow_sparse = false;   // kitti: accept a subset of the frames of poses.txt
  // Ground truth from a file instead of (or where the input has none) the input's own:
  fs::path poses;
  std::string poses_format = "kitti";  // "kitti": 12 numbers a line, one pose per frame in order;
                                       // "tum": "t x y z qx qy qz qw", matched by nearest time
  double poses_tolerance_s = 0.05;     // tum: a frame's nearest pose must be this close in time
  // Bags (ROS 1, MCAP): the most uncompressed bytes one chunk may declare. A larger chunk is
  // refused before anything is decompressed (a decompression bomb); recorders write chunks of a
  // few MB (rosbag 768 KiB, MCAP writers 768 KiB to 4 MiB; a chunk grows only to hold one
  // bigger message). It also bounds the decompressed chunks kept in memory. Default 256 MiB.
  std::uint64_t max_chunk_bytes = std::uint64_t{256} << 20;
  // ROS 2 bags compressed by file (zstd, *.db3.zstd): each storage file is decompressed to a
  // temporary file (in TMPDIR, removed at once: it lives only while the bag is open) of at most
  // this many bytes, and never more than the free space there less 64 MiB. Default 64 GiB.
  // Bags compressed by message take max_chunk_bytes as the bound of one message.
  std::uint64_t max_file_bytes = std::uint64_t{64} << 30;
};

// Opens PATH as a sequence (see the list at the top). Throws dsc::Error (bad input, naming the
// file) when it cannot.
OpenedSource open_input(const fs::path& path, const InputOptions& options = {});

// KITTI layout DIR (or DIR/velodyne). Label: the folder name ("00"). allow_sparse: accept a
// folder holding only some of the scans (see io::KittiSequenceOptions). Where DIR/labels/ holds
// SemanticKITTI .label files, frames carry PointCloud::labels, info.fields ends in
// "label:uint32" and the id differs from the unlabelled folder's.
OpenedSource open_kitti(const fs::path& dir, bool allow_sparse = false);

// The simulator along the real trajectory SIM_ROOT/NN (poses.txt, times.txt, calib.txt; a folder
// without calib.txt, like the shared data's 03, is simulated with KITTI 00's Tr, sim::kitti_tr(),
// and its id carries "kittiTr"). A sequence missing from SIM_ROOT is taken from builtin_data()
// when it is there (`val-city`, `demo`: no --sim-root needed); the id does not name the folder.
// Throws dsc::Error when the simulator is not built or the trajectory is in neither.
struct SimSourceOptions {
  fs::path root;                    // folder holding NN/poses.txt ... (the real KITTI ground truth)
  std::uint64_t seed = 0;           // world + sensor noise seed
  std::string sensor = "hdl64e";    // sim::SensorConfig::preset name
  // "kitti": the world of sim::kitti_world_profile(NN) (difficulty calibrated per sequence; the
  // defaults where NN has no profile); "none": sim::WorldConfig{} for every sequence; "random":
  // sim::randomized_world_profile(seed, NN) (domain randomisation for training worlds).
  std::string world_profile = "kitti";
  // Knobs set on top of the profile (sim::set_world_knob names: variety, parked_occupancy, ...);
  // they enter the id, so a changed knob never reuses another world's cached descriptors.
  std::vector<std::pair<std::string, double>> world_changes;
  // Only frames [first, last) of the trajectory (last exclusive; SIZE_MAX: to its end); the world
  // is built along them.
  std::optional<std::pair<std::size_t, std::size_t>> frames;
  // A revisit drive, the benchmark of what real revisits look like (docs/loop_closure.md): the
  // drive, then a second pass along it (sim::revisit_pass, seeded by `seed`) rendered in the
  // same world, as one sequence. The second pass drives up to revisit_lateral_m to the side,
  // with up to revisit_yaw_deg of yaw jitter, reverse over a share revisit_reverse of its
  // stretches, 10 000 s later (every parked car and pedestrian drawn anew), seen by
  // revisit_sensor (empty: the drive's sensor; another one is mounted at the drive's sensor's
  // height). Poses and times are those of both passes.
  bool revisit = false;
  double revisit_lateral_m = 2.5;
  double revisit_yaw_deg = 3.0;
  double revisit_reverse = 0.25;
  std::string revisit_sensor;
};
OpenedSource open_simulated(const std::string& sequence, const SimSourceOptions& options);

// The LiDAR poses (world = first LiDAR frame, as Trajectory::lidar_pose) that the first `n`
// frames of a simulated source were rendered at: the trajectory's x, y and yaw, the world road's
// height, pitch and roll (sim::SimulatedSequence::rendered_lidar_pose). The ground truth of what
// the scans show; nullopt for any other source.
std::optional<std::vector<Eigen::Matrix4d>> rendered_lidar_poses(const FrameSource& source, std::size_t n);

// Several sources end to end as one: local frame indices run on, poses of part k are shifted by
// k * offset_m along camera x and times by the preceding parts' span + offset_s, so every pair
// across parts is a negative (> 20 m, > 30 s apart) and never a positive.
class ConcatSource : public FrameSource {
 public:
  ConcatSource(std::vector<std::shared_ptr<const FrameSource>> parts, std::string name,
               double offset_m = 1e5, double offset_s = 1e4);
  std::string name() const override { return name_; }
  std::size_t size() const override { return trajectory_.size(); }
  PointCloud frame(std::size_t i) const override;
  const Trajectory& trajectory() const override { return trajectory_; }
  std::size_t part_of(std::size_t i) const;  // which part frame i comes from
  std::size_t parts() const { return parts_.size(); }
  const FrameSource& part(std::size_t k) const { return *parts_.at(k); }
  double offset_m() const { return offset_m_; }
  std::size_t start_of(std::size_t part) const { return starts_.at(part); }

 private:
  std::vector<std::shared_ptr<const FrameSource>> parts_;
  std::vector<std::size_t> starts_;
  std::string name_;
  double offset_m_ = 0.0;
  Trajectory trajectory_;
};
OpenedSource concat_sources(const std::vector<OpenedSource>& parts);

}  // namespace dsc::sources
