#pragma once
// KITTI-style ground truth of a sequence: camera-0 poses (poses.txt), times (times.txt) and the
// velodyne->camera-0 calibration Tr (calib.txt). The LiDAR pose is Tr^-1 * P * Tr.
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dsc {

struct Trajectory {
  std::vector<Eigen::Matrix4d> camera_poses;  // pose of camera 0 in the first camera-0 frame
  std::vector<double> times;                  // seconds, one per frame
  Eigen::Matrix4d Tr = Eigen::Matrix4d::Identity();  // velodyne -> camera 0

  std::size_t size() const noexcept { return camera_poses.size(); }
  bool has_times() const noexcept { return times.size() == camera_poses.size(); }

  // Pose of the LiDAR of frame i in the frame of the first LiDAR pose: Tr^-1 * P_i * Tr.
  Eigen::Matrix4d lidar_pose(std::size_t i) const {
    return Tr.inverse() * camera_poses.at(i) * Tr;
  }
  // Position on the ground plane used by the evaluation protocol: camera x and z.
  Eigen::Vector2d ground_xz(std::size_t i) const {
    const auto& P = camera_poses.at(i);
    return {P(0, 3), P(2, 3)};
  }
};

}  // namespace dsc
