#pragma once
// A procedural drive for the demo data (data/demo): a closed circuit of rounded-rectangle shape
// with a gentle hill, driven once and then continued over its start, so the second pass revisits
// the first more than 30 s later. Poses are written in KITTI's camera-0 convention with KITTI 00's
// velodyne->camera calibration.
#include "dsc/trajectory.hpp"

namespace dsc::sim {

struct DemoTrajectoryConfig {
  double length = 130.0;       // metres, straight sides of the circuit
  double width = 70.0;
  double corner_radius = 15.0;
  double speed = 8.0;          // m/s on average (+-1.5 m/s, slower at corners)
  double revisit = 110.0;      // metres driven again after the lap closes
  double hill_height = 2.0;    // metres, a sinusoidal rise and fall over the lap
  double rate = 10.0;          // frames a second
};

Trajectory make_demo_trajectory(const DemoTrajectoryConfig& config = {});

// KITTI 00's Tr (velodyne -> camera 0).
Eigen::Matrix4d kitti_tr();

}  // namespace dsc::sim
