#pragma once
// Anything that yields scans with ground truth: a KITTI-layout folder on disk or the simulator
// rendering on the fly. Evaluation and training only ever see this interface.
#include <cstddef>
#include <string>
#include <vector>

#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"
#include "dsc/trajectory.hpp"

namespace dsc {

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual std::string name() const = 0;          // e.g. "00" or "sim-08"
  virtual std::size_t size() const = 0;          // number of frames
  virtual PointCloud frame(std::size_t i) const = 0;  // LiDAR frame; thread-safe
  virtual const Trajectory& trajectory() const = 0;   // poses, times, calibration

  Eigen::Matrix4d lidar_pose(std::size_t i) const { return trajectory().lidar_pose(i); }
  double time(std::size_t i) const { return trajectory().times.at(i); }
};

// The `count` frames before `frame` (fewer at the start), the nearest first, each with its sensor
// pose in `frame`'s sensor frame from the source's trajectory: what a method with
// past_frames() > 0 is given with `frame` (Method::describe_with_past).
inline std::vector<PastFrame> past_frames(const FrameSource& source, std::size_t frame, int count) {
  std::vector<PastFrame> past;
  if (count <= 0) return past;
  const Eigen::Matrix4d now_inverse = source.lidar_pose(frame).inverse();
  for (std::size_t n = 1; n <= static_cast<std::size_t>(count) && n <= frame; ++n)
    past.push_back({source.frame(frame - n), now_inverse * source.lidar_pose(frame - n)});
  return past;
}

}  // namespace dsc
