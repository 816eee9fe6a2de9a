#include "dsc/distance.hpp"

#include <cmath>

namespace dsc {

double l2_squared(const float* a, const float* b, std::size_t dim) noexcept {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  std::size_t j = 0;
  for (; j + 4 <= dim; j += 4) {
    const double d0 = static_cast<double>(a[j]) - b[j], d1 = static_cast<double>(a[j + 1]) - b[j + 1];
    const double d2 = static_cast<double>(a[j + 2]) - b[j + 2], d3 = static_cast<double>(a[j + 3]) - b[j + 3];
    s0 += d0 * d0;
    s1 += d1 * d1;
    s2 += d2 * d2;
    s3 += d3 * d3;
  }
  for (; j < dim; ++j) {
    const double d = static_cast<double>(a[j]) - b[j];
    s0 += d * d;
  }
  return (s0 + s1) + (s2 + s3);
}

double l2_distance(const float* a, const float* b, std::size_t dim) noexcept { return std::sqrt(l2_squared(a, b, dim)); }

}  // namespace dsc
