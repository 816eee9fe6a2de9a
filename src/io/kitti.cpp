// KITTI velodyne .bin scans and the KITTI-layout sequence folder.
#include <algorithm>
#include <string>
#include <system_error>
#include <utility>

#include "dsc/atomic_file.hpp"
#include "dsc/files.hpp"
#include "dsc/io.hpp"
#include "file_buffer.hpp"

namespace dsc::io {

PointCloud read_kitti_bin(const fs::path& path) {
  detail::InputFile f(path);
  PointCloud cloud;
  cloud.points.resize(f.record_count(sizeof(Point)));  // an empty file is a valid empty scan
  f.read(cloud.points.data(), cloud.points.size() * sizeof(Point));
  detail::drop_non_finite(cloud.points);
  return cloud;
}

PointCloud read_labelled_kitti_bin(const fs::path& bin, const fs::path& label) {
  detail::InputFile f(bin);
  PointCloud cloud;
  cloud.points.resize(f.record_count(sizeof(Point)));
  f.read(cloud.points.data(), cloud.points.size() * sizeof(Point));
  const std::vector<std::uint32_t> raw = read_labels(label);
  if (raw.size() != cloud.points.size()) {
    throw file_error(label.string(), std::to_string(raw.size()) + " labels but the scan " + bin.string() + " has " +
                                         std::to_string(cloud.points.size()) + " points");
  }
  cloud.labels.resize(raw.size());
  std::size_t kept = 0;
  for (std::size_t k = 0; k < raw.size(); ++k) {
    if (!detail::finite_point(cloud.points[k])) continue;
    cloud.points[kept] = cloud.points[k];
    cloud.labels[kept] = static_cast<std::uint16_t>(raw[k] & 0xffffu);
    ++kept;
  }
  cloud.points.resize(kept);
  cloud.labels.resize(kept);
  return cloud;
}

void write_labels(const fs::path& path, const std::vector<std::uint16_t>& labels) {
  const std::vector<std::uint32_t> raw(labels.begin(), labels.end());
  AtomicFile out(path);
  out.write(raw.data(), raw.size() * sizeof(std::uint32_t));
  out.commit();
}

void write_kitti_bin(const fs::path& path, const PointCloud& cloud) {
  AtomicFile out(path);
  out.write(cloud.points.data(), cloud.points.size() * sizeof(Point));
  out.commit();
}

namespace {

// "000123.bin" -> 123; anything else (other extensions, non-digit names) -> false.
bool frame_number(const fs::path& file, std::size_t& index) {
  if (file.extension() != ".bin") return false;
  const std::string stem = file.stem().string();
  if (stem.empty() || stem.size() > 18) return false;
  std::size_t v = 0;
  for (char c : stem) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::size_t>(c - '0');
  }
  index = v;
  return true;
}

std::string frame_name(std::size_t index) {
  std::string s = std::to_string(index);
  if (s.size() < 6) s.insert(0, 6 - s.size(), '0');
  return s + ".bin";
}

}  // namespace

KittiSequence::KittiSequence(const fs::path& dir, const KittiSequenceOptions& options)
    : sparse_(options.allow_sparse) {
  fs::path d = dir.lexically_normal();
  if (d.filename().empty() && d.has_parent_path()) d = d.parent_path();  // "seq/00/" -> "seq/00"
  std::error_code ec;
  if (!fs::is_directory(d, ec)) {
    throw file_error(d.string(), fs::exists(d, ec) ? "is not a folder (expected a KITTI sequence folder)" : "no such folder");
  }
  fs::path scans;
  if (fs::is_directory(d / "velodyne", ec)) {
    dir_ = d;
    scans = d / "velodyne";
  } else if (d.filename() == "velodyne") {
    dir_ = d.has_parent_path() ? d.parent_path() : fs::path(".");
    scans = d;
  } else {  // a folder holding the .bin frames itself (a user's raw scans)
    dir_ = d;
    scans = d;
  }
  name_ = dir_.filename().string();
  if (name_.empty() || name_ == ".") name_ = fs::absolute(dir_, ec).filename().string();

  std::vector<std::pair<std::size_t, fs::path>> found;
  for (const auto& entry : fs::directory_iterator(scans, ec)) {
    std::size_t index = 0;
    if (!frame_number(entry.path(), index)) continue;
    refuse_special_file(entry.path());  // a FIFO named 000003.bin is refused, not skipped
    if (entry.is_regular_file(ec)) found.emplace_back(index, entry.path());
  }
  if (ec) throw file_error(scans.string(), "cannot list folder: " + ec.message());
  if (found.empty()) {
    throw file_error(scans.string(), scans == dir_ ? "no velodyne/ folder and no frame files (NNNNNN.bin) here "
                                                     "(ground truth alone: read_trajectory)"
                                                   : "no frame files (NNNNNN.bin) in this folder");
  }
  std::sort(found.begin(), found.end());
  for (std::size_t k = 1; k < found.size(); ++k) {
    if (found[k].first == found[k - 1].first) {
      throw file_error(scans.string(), "two files for frame " + std::to_string(found[k].first) + ": " +
                                           found[k - 1].second.filename().string() + " and " +
                                           found[k].second.filename().string());
    }
  }
  frames_.reserve(found.size());
  indices_.reserve(found.size());
  for (auto& [index, path] : found) {
    indices_.push_back(index);
    frames_.push_back(std::move(path));
  }

  const fs::path poses = dir_ / "poses.txt";
  const bool have_poses = fs::exists(poses, ec);
  Trajectory full;
  if (have_poses) {
    full = read_trajectory(dir_);
  } else {
    // Scans without ground truth keep their calibration and, one per frame, their times (a later
    // session relocalised against a map turns the map's camera poses into LiDAR poses with Tr).
    const fs::path calib = dir_ / "calib.txt", times = dir_ / "times.txt";
    if (fs::exists(calib, ec)) full.Tr = read_calib_tr(calib);
    if (!options.allow_sparse && fs::exists(times, ec)) {
      full.times = read_times(times);
      if (full.times.size() != frames_.size())
        throw file_error(times.string(), std::to_string(full.times.size()) + " times for " +
                                             std::to_string(frames_.size()) + " scans in " + scans.string());
    }
  }

  if (!options.allow_sparse) {
    if (have_poses && frames_.size() != full.size()) {
      throw file_error(scans.string(), std::to_string(frames_.size()) + " scans but " + poses.string() + " has " +
                                           std::to_string(full.size()) +
                                           " poses (a partial folder needs KittiSequenceOptions::allow_sparse)");
    }
    for (std::size_t k = 0; k < indices_.size(); ++k) {
      if (indices_[k] != k) {
        throw file_error(scans.string(), "frames are not contiguous: " + frame_name(k) + " is missing (" +
                                             std::to_string(frames_.size()) + " scans, last " +
                                             frames_.back().filename().string() +
                                             "; a partial folder needs KittiSequenceOptions::allow_sparse)");
      }
    }
    trajectory_ = std::move(full);
    return;
  }

  if (!have_poses) {
    trajectory_.Tr = full.Tr;
    return;
  }
  if (indices_.back() >= full.size()) {
    throw file_error(frames_.back().string(), "frame " + std::to_string(indices_.back()) + " has no pose: " +
                                                  poses.string() + " has " + std::to_string(full.size()) + " poses");
  }
  trajectory_.Tr = full.Tr;
  trajectory_.camera_poses.reserve(indices_.size());
  trajectory_.times.reserve(indices_.size());
  for (std::size_t index : indices_) {
    trajectory_.camera_poses.push_back(full.camera_poses[index]);
    trajectory_.times.push_back(full.times[index]);
  }
}

fs::path KittiSequence::label_path(std::size_t i) const {
  return dir_ / "labels" / (frames_.at(i).stem().string() + ".label");
}

PointCloud KittiSequence::frame(std::size_t i) const {
  const fs::path& bin = frames_.at(i);
  const fs::path label = label_path(i);
  std::error_code ec;
  if (fs::is_regular_file(label, ec)) return read_labelled_kitti_bin(bin, label);
  return read_kitti_bin(bin);
}

}  // namespace dsc::io
