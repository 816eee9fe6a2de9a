#pragma once
// A LiDAR scan in the sensor frame: x forward, y left, z up (metres), intensity as read.
#include <cstddef>
#include <vector>

namespace dsc {

struct Point {
  float x = 0.f;
  float y = 0.f;
  float z = 0.f;
  float intensity = 0.f;
};
static_assert(sizeof(Point) == 16, "Point must be 4 packed floats (the KITTI .bin record)");

struct PointCloud {
  std::vector<Point> points;

  std::size_t size() const noexcept { return points.size(); }
  bool empty() const noexcept { return points.empty(); }
};

}  // namespace dsc
