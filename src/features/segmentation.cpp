#include "dsc/segmentation.hpp"

#include <cmath>
#include <string>

#include "dsc/error.hpp"

namespace dsc {

void SegmentationConfig::validate() const {
  if (num_sectors <= 0 || num_rings <= 0 || !(max_range > 0.0) || !std::isfinite(max_range))
    throw Error("segmentation: num_sectors, num_rings and max_range must be positive (got " +
                std::to_string(num_sectors) + ", " + std::to_string(num_rings) + ", " +
                std::to_string(max_range) + ")");
}

std::int32_t segment_of(float xf, float yf, const SegmentationConfig& c) {
  const double x = xf, y = yf;
  if (!std::isfinite(x) || !std::isfinite(y)) return kNoSegment;
  const double lambda = std::sqrt(x * x + y * y);
  if (lambda > c.max_range) return kNoSegment;
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  double theta = std::atan2(y, x);  // (-pi, pi]
  if (theta < 0.0) theta += kTwoPi;  // [0, 2pi]
  // Multiply first: lambda = j * Lmax / Nr then gives exactly ring j.
  int ring = static_cast<int>(std::floor(lambda * c.num_rings / c.max_range));
  // Divide first: theta = pi or pi/2 then gives the exact sector edge (0.5 * Ns, 0.25 * Ns).
  int sector = static_cast<int>(std::floor(theta / kTwoPi * c.num_sectors));
  if (ring >= c.num_rings) ring = c.num_rings - 1;          // lambda == Lmax
  if (sector >= c.num_sectors) sector = c.num_sectors - 1;  // theta rounded up to 2pi
  return sector * c.num_rings + ring;
}

std::vector<std::int32_t> segment_indices(const PointCloud& cloud, const SegmentationConfig& config) {
  config.validate();
  std::vector<std::int32_t> out(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    out[i] = std::isfinite(p.z) ? segment_of(p.x, p.y, config) : kNoSegment;
  }
  return out;
}

}  // namespace dsc
