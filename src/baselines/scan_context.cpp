// Scan Context (Kim & Kim, IROS 2018), written from the paper and the behaviour described in
// notes/scan-context-reference.md. See docs/baselines.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "dsc/baselines.hpp"
#include "polar.hpp"
#include "sc_common.hpp"

namespace dsc {

using namespace baselines_detail;

ScanContext::ScanContext(ScanContextConfig config) : config_(config) {
  if (config_.num_rings < 1 || config_.num_sectors < 1 || !(config_.max_radius > 0.0) ||
      config_.search_radius < 0 || config_.candidates < 1)
    throw Error("ScanContextConfig: num_rings, num_sectors, max_radius, candidates must be > 0 "
                "and search_radius >= 0");
}

Descriptor ScanContext::describe(const PointCloud& cloud) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  const PolarGrid grid(R, S, config_.max_radius);
  constexpr float kEmpty = -std::numeric_limits<float>::infinity();
  std::vector<float> image(static_cast<std::size_t>(R) * S, kEmpty);
  const double h = config_.lidar_height;
  grid.for_each(cloud, [&](int bin, const Point& p) {
    const float v = static_cast<float>(p.z + h);
    if (image[bin] < v) image[bin] = v;
  });
  for (float& v : image)
    if (v == kEmpty) v = 0.f;

  Descriptor d;
  d.rows = static_cast<std::uint32_t>(R);
  d.cols = static_cast<std::uint32_t>(S);
  d.values = std::move(image);
  finish_polar_descriptor(d, R, S);
  return d;
}

double ScanContext::distance_at_shift(const Descriptor& a, const Descriptor& b, int shift) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  check_polar_descriptor(a, "sc", R, S, 2);
  check_polar_descriptor(b, "sc", R, S, 2);
  const auto na = column_sq_norms(a.values.data(), R, S);
  const auto nb = column_sq_norms(b.values.data(), R, S);
  const double sim =
      mean_column_cosine(a.values.data(), na.data(), b.values.data(), nb.data(), R, S, wrap(shift, S));
  return std::isnan(sim) ? 1.0 : 1.0 - sim;
}

std::pair<double, int> ScanContext::distance(const Descriptor& a, const Descriptor& b) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  check_polar_descriptor(a, "sc", R, S, 2);
  check_polar_descriptor(b, "sc", R, S, 2);

  std::vector<int> shifts;
  if (config_.full_search || 2 * config_.search_radius + 1 >= S) {
    for (int s = 0; s < S; ++s) shifts.push_back(s);
  } else {
    // Sector keys (column means) align first: the shift minimising their L2 difference.
    const float* ka = a.aux.data();
    const float* kb = b.aux.data();
    int s0 = 0;
    double best = std::numeric_limits<double>::infinity();
    for (int s = 0; s < S; ++s) {
      double sum = 0.0;
      for (int j = 0; j < s; ++j) sum += (double(ka[j]) - kb[j - s + S]) * (double(ka[j]) - kb[j - s + S]);
      for (int j = s; j < S; ++j) sum += (double(ka[j]) - kb[j - s]) * (double(ka[j]) - kb[j - s]);
      if (sum < best) {
        best = sum;
        s0 = s;
      }
    }
    for (int i = -config_.search_radius; i <= config_.search_radius; ++i)
      shifts.push_back(wrap(s0 + i, S));
    std::sort(shifts.begin(), shifts.end());  // ties go to the smallest shift, as the reference
  }

  const auto na = column_sq_norms(a.values.data(), R, S);
  const auto nb = column_sq_norms(b.values.data(), R, S);
  return best_shift(shifts, [&](int s) {
    return 1.0 - mean_column_cosine(a.values.data(), na.data(), b.values.data(), nb.data(), R, S, s);
  });
}

double ScanContext::similarity(const Descriptor& a, const Descriptor& b) const {
  return -distance(a, b).first;
}

std::optional<double> ScanContext::relative_yaw(const Descriptor& a, const Descriptor& b) const {
  return shift_to_yaw(distance(a, b).second, config_.num_sectors);
}

}  // namespace dsc
