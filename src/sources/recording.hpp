#pragma once
// Private pieces of dsc_sources: the base of every recorded sequence (frames read on demand,
// times per frame, ground truth attached after opening), the ground-truth matcher and the
// openers of each kind.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsc/sources.hpp"
#include "dsc/sources/parse.hpp"

namespace dsc::sources::detail {

// trajectory_.times holds the frame times when the recording has them (also without poses);
// camera_poses is empty until ground truth is attached.
class Recording : public FrameSource {
 public:
  std::string name() const override { return name_; }
  const Trajectory& trajectory() const override { return trajectory_; }
  void set_trajectory(Trajectory t) { trajectory_ = std::move(t); }
  const std::vector<double>& times() const { return trajectory_.times; }

 protected:
  std::string name_;
  Trajectory trajectory_;
};

// Velodyne-style LiDAR axes (x forward, y left, z up) -> KITTI camera-0 axes (x right, y down,
// z forward): the Tr of ground truth given as LiDAR / vehicle poses, so that the protocol's
// camera x-z ground plane is the LiDAR's x-y plane.
Eigen::Matrix4d lidar_axes_tr();

// Ground truth for frames at `times` from poses matched by nearest time (within tolerance_s);
// throws naming `file` when a frame has no pose that close. Poses are LiDAR poses (z up):
// the trajectory gets Tr = lidar_axes_tr().
Trajectory match_poses(const std::vector<double>& times, std::vector<StampedPose> poses, double tolerance_s,
                       const std::string& file);

// --poses FILE --poses-format kitti|tum for a recording with `times` (empty: none) and
// `frames` frames. kitti: one pose per frame, camera-0 poses with calib.txt's Tr where a calib.txt
// lies beside FILE, LiDAR poses (z up) otherwise; frames without times get 10 Hz times.
Trajectory read_ground_truth(const fs::path& file, const std::string& format, double tolerance_s,
                             const std::vector<double>& times, std::size_t frames);

// FNV-1a of `text` as 16 hex digits (source ids).
std::string id_hash(const std::string& text);
// Canonical path, size and modification time of a file: what identifies a recording's bytes.
std::string file_identity(const fs::path& path);
// Natural order: digit runs compare by value ("2.pcd" < "10.pcd").
bool natural_less(const std::string& a, const std::string& b);
// The whole of a small text file (ground truth), or its first max_bytes bytes.
std::string read_text(const fs::path& path, std::size_t max_bytes = ~std::size_t{0});

// Completes an opened recording: ground truth from options.poses where given, label, id (kind,
// label and a hash of `identity` with the frame count and the poses file).
OpenedSource finish_recording(std::shared_ptr<Recording> rec, OpenedSource o, const InputOptions& options,
                              const std::string& identity);
// sensor_msgs/PointCloud2 (ROS 1) or sensor_msgs/msg/PointCloud2 (ROS 2).
bool is_pointcloud2_type(const std::string& type);
// A LiDAR topic's type: PointCloud2, or a Livox CustomMsg (dsc/sources/livox.hpp).
bool is_lidar_type(const std::string& type);
// The LiDAR topic to read: `wanted`, else the only LiDAR topic; an error listing the topics
// otherwise.
std::string choose_topic(const std::vector<TopicInfo>& topics, const std::string& wanted, const std::string& file);

// The scans of the chosen topic's messages: PointCloud2 or Livox CustomMsg (by the topic's type in
// `info`), serialised for ROS 1 or in CDR. Errors name `name`.
class LidarDecoder {
 public:
  LidarDecoder(const InputInfo& info, bool cdr);
  PointCloud points(std::string_view bytes, const std::string& name) const;
  std::vector<std::string> fields(std::string_view bytes, const std::string& name) const;  // `dsc info`

 private:
  bool livox_ = false;
  bool cdr_ = false;
};

// The storage files of a ROS 2 bag: PATH itself, or the `ext` files of the folder PATH in natural
// order (rosbag2 names its splits NAME_0, NAME_1, ...).
std::vector<fs::path> ros2_bag_files(const fs::path& path, const std::string& ext);

// The openers open_input dispatches to (each fills source, label, id, info).
OpenedSource open_scan_folder(const fs::path& dir, const InputOptions& options);
OpenedSource open_scan_file(const fs::path& file, const InputOptions& options);
OpenedSource open_rosbag(const fs::path& file, const InputOptions& options);
OpenedSource open_ros2(const fs::path& path, const InputOptions& options);
OpenedSource open_mcap(const fs::path& file, const InputOptions& options);
OpenedSource open_mulran(const fs::path& dir, const InputOptions& options);
OpenedSource open_nclt(const fs::path& dir, const InputOptions& options);

}  // namespace dsc::sources::detail
