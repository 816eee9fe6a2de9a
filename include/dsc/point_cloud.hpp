#pragma once
// A LiDAR scan in the sensor frame: x forward, y left, z up (metres), intensity as read, and
// optionally a SemanticKITTI class per point (dsc/semantic.hpp).
#include <cstddef>
#include <cstdint>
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
  // Raw SemanticKITTI class of each point (the low 16 bits of a .label record), parallel to
  // `points`; empty when the scan has no labels. Read from labels/%06d.label next to velodyne/,
  // written by the simulator. Code that drops or reorders points keeps it parallel.
  std::vector<std::uint16_t> labels;

  std::size_t size() const noexcept { return points.size(); }
  bool empty() const noexcept { return points.empty(); }
  bool labelled() const noexcept { return !labels.empty() && labels.size() == points.size(); }
};

}  // namespace dsc
