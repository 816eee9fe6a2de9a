#pragma once
// Summary statistics of a scan used to compare simulated with real scans (dsc simcheck): point
// count, points per beam (real scans have no ring field, so points are binned by elevation angle
// to the nearest beam of the sensor), range histogram and ground share.
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "dsc/point_cloud.hpp"
#include "dsc/sim/sensor.hpp"

namespace dsc::sim {

// Range bins of the histogram (metres, 3-D range): [0,5) [5,10) [10,15) [15,20) [20,45) [45,inf).
inline constexpr std::array<double, 6> kRangeBinEdges = {0.0, 5.0, 10.0, 15.0, 20.0, 45.0};

struct ScanStats {
  std::size_t points = 0;
  std::vector<std::size_t> per_beam;    // by nearest beam elevation, sensor order
  std::array<double, 6> range_share{};  // fraction of points per range bin
  double ground_share = 0.0;            // fraction with z below ground_z_max (sensor frame)
  double max_range = 0.0;
  double below_cutoff_share = 0.0;      // fraction below the sensor's ego_min_elevation_deg
};

// ground_z_max: points lower than this (sensor frame) count as ground; defaults to
// 0.25 m above the road under a sensor mounted at sensor.mount_height.
ScanStats scan_stats(const PointCloud& cloud, const SensorConfig& sensor, double ground_z_max);
ScanStats scan_stats(const PointCloud& cloud, const SensorConfig& sensor);

// Sum over bins of min(a_i, b_i) of two normalised histograms (1 = identical).
double histogram_intersection(const std::array<double, 6>& a, const std::array<double, 6>& b);
double histogram_intersection(const std::vector<std::size_t>& a, const std::vector<std::size_t>& b);

// Bird's-eye views of clouds side by side (one panel each, +-half_extent metres around the
// sensor, coloured by height), with a title per panel. Written atomically as PNG.
void write_bev_png(const std::filesystem::path& path,
                   const std::vector<std::pair<std::string, const PointCloud*>>& panels,
                   double half_extent = 50.0, int panel_pixels = 640);

}  // namespace dsc::sim
