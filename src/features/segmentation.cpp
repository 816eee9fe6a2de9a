#include "dsc/segmentation.hpp"

#include <cmath>
#include <string>

#include "dsc/error.hpp"
#include "polar_grid.hpp"

namespace dsc {

void SegmentationConfig::validate() const {
  if (num_sectors <= 0 || num_rings <= 0 || !(max_range > 0.0) || !std::isfinite(max_range))
    throw Error("segmentation: num_sectors, num_rings and max_range must be positive (got " +
                std::to_string(num_sectors) + ", " + std::to_string(num_rings) + ", " +
                std::to_string(max_range) + ")");
}

std::int32_t segment_of(float x, float y, const SegmentationConfig& c) { return detail::PolarGrid(c).segment(x, y); }

std::vector<std::int32_t> segment_indices(const PointCloud& cloud, const SegmentationConfig& config) {
  config.validate();
  const detail::PolarGrid grid(config);
  std::vector<std::int32_t> out(cloud.size());
  const Point* points = cloud.points.data();
  grid.for_each(points, cloud.size(), [&](std::size_t i, std::int32_t s) {
    out[i] = std::isfinite(points[i].z) ? s : kNoSegment;
  });
  return out;
}

}  // namespace dsc
