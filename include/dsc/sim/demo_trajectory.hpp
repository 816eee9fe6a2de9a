#pragma once
// A procedural drive for the demo data (data/demo): a closed circuit of rounded-rectangle shape
// with a gentle hill, driven once and then continued over its start, so the second pass revisits
// the first more than 30 s later. Poses are written in KITTI's camera-0 convention with KITTI 00's
// velodyne->camera calibration.
#include <cstdint>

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

// A procedural city drive for validation (data/val-city): a seeded random walk over a grid of
// streets (blocks of random length), straight on or turning at each junction, never U-turning,
// with rounded corners. It revisits streets in both directions and crosses junctions at right
// angles, the cases the KITTI test sequences hold (05's junctions, 08's reverse revisits), on
// a road network that no KITTI trajectory shares (docs/training.md, validation).
struct CityTrajectoryConfig {
  int blocks_x = 4;              // grid of (blocks_x + 1) x (blocks_y + 1) junctions
  int blocks_y = 4;
  double block_min = 80.0;       // metres, each row / column spacing uniform in [min, max]
  double block_max = 140.0;
  int edges = 24;                // streets driven (junction to junction)
  double turn_probability = 0.5;  // at a junction: turn (left or right alike) rather than go on
  double corner_radius = 12.0;
  double speed = 8.0;            // m/s (1.5 m/s slower in corners)
  double rate = 10.0;            // frames a second
};
Trajectory make_city_trajectory(const CityTrajectoryConfig& config, std::uint64_t seed);

// KITTI 00's Tr (velodyne -> camera 0).
Eigen::Matrix4d kitti_tr();

}  // namespace dsc::sim
