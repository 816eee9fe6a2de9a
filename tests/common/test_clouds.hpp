#pragma once
// Scans for tests: the real KITTI scans of ../shared/data and rigid turns of a cloud.
#include <cmath>
#include <cstdio>
#include <string>

#include "dsc/io.hpp"
#include "dsc/point_cloud.hpp"
#include "test_data.hpp"

namespace dsc::test {

// Real scan `frame` of KITTI sequence `seq` in the shared data (callers skip without it).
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

}  // namespace dsc::test
