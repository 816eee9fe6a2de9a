#pragma once
// Helpers of the baselines tests: real scans of ../shared/data and rigid perturbations.
#include <cmath>
#include <string>

#include "dsc/io.hpp"
#include "dsc/point_cloud.hpp"
#include "test_data.hpp"

namespace dsc::test {

inline PointCloud kitti_scan(const std::string& seq, int frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.bin", frame);
  return io::read_kitti_bin(shared_data() / "kitti" / "sequences" / seq / "velodyne" / name);
}

// Every point rotated by `deg` degrees about z (counter-clockwise seen from above).
inline PointCloud rotated_z(const PointCloud& in, double deg) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  PointCloud out = in;
  for (auto& p : out.points) {
    const double x = p.x, y = p.y;
    p.x = static_cast<float>(c * x - s * y);
    p.y = static_cast<float>(s * x + c * y);
  }
  return out;
}

// The points whose azimuth (atan2(y, x) in [0, 360) degrees) lies in [from, to) removed.
inline PointCloud without_azimuths(const PointCloud& in, double from_deg, double to_deg) {
  PointCloud out;
  for (const auto& p : in.points) {
    double az = std::atan2(double(p.y), double(p.x)) * 180.0 / M_PI;
    if (az < 0) az += 360.0;
    if (az >= from_deg && az < to_deg) continue;
    out.points.push_back(p);
  }
  return out;
}

}  // namespace dsc::test
