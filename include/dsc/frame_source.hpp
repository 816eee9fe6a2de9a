#pragma once
// Anything that yields scans with ground truth: a KITTI-layout folder on disk or the simulator
// rendering on the fly. Evaluation and training only ever see this interface.
#include <cstddef>
#include <string>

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

}  // namespace dsc
