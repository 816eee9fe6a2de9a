// Intensity Scan Context (Wang, Wang & Xie, ICRA 2020), written from the paper. Same polar grid
// and index rules as Scan Context; bin = max intensity; matching: geometric (binary occupancy)
// shift search, then intensity similarity at that shift. See docs/baselines.md.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "dsc/baselines.hpp"
#include "polar.hpp"
#include "sc_common.hpp"

namespace dsc {

using namespace baselines_detail;

IntensityScanContext::IntensityScanContext(IntensityScanContextConfig config) : config_(config) {
  if (config_.num_rings < 1 || config_.num_rings > 64 || config_.num_sectors < 1 ||
      !(config_.max_radius > 0.0) || config_.candidates < 1)
    throw Error("IntensityScanContextConfig: num_rings must be in 1..64, num_sectors, "
                "max_radius and candidates > 0");
}

Descriptor IntensityScanContext::describe(const PointCloud& cloud) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  const PolarGrid grid(R, S, config_.max_radius);
  const std::size_t n = static_cast<std::size_t>(R) * S;
  std::vector<float> image(n, 0.f);
  std::vector<float> occupied(n, 0.f);
  if (config_.mean_intensity) {
    std::vector<double> sum(n, 0.0);
    grid.for_each(cloud, [&](int bin, const Point& p) {
      sum[bin] += std::isfinite(p.intensity) ? p.intensity : 0.f;
      occupied[bin] += 1.f;  // point count for now
    });
    for (std::size_t i = 0; i < n; ++i)
      if (occupied[i] > 0.f) {
        image[i] = static_cast<float>(sum[i] / occupied[i]);
        occupied[i] = 1.f;
      }
  } else {
    grid.for_each(cloud, [&](int bin, const Point& p) {
      const float v = std::isfinite(p.intensity) ? p.intensity : 0.f;
      if (occupied[bin] == 0.f || image[bin] < v) image[bin] = v;
      occupied[bin] = 1.f;
    });
  }
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(R);
  d.cols = static_cast<std::uint32_t>(S);
  d.key = row_means(image, R, S);
  const auto norms = column_means_and_norms(image, R, S);
  d.aux = std::move(occupied);
  d.aux.insert(d.aux.end(), norms.begin() + S, norms.end());
  d.values = std::move(image);
  return d;
}

namespace {

// The shift s minimising sum_j popcount(a[j] xor b[j - s]) over every shift (ties: the
// smallest), and that count.
DSC_POPCNT_CLONES
int best_xor_shift(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b,
                   int& shift) {
  const int S = static_cast<int>(a.size());
  int best = std::numeric_limits<int>::max();
  shift = 0;
  for (int s = 0; s < S; ++s) {
    int x = 0;
    for (int j = 0; j < s; ++j) x += __builtin_popcountll(a[j] ^ b[j - s + S]);
    for (int j = s; j < S; ++j) x += __builtin_popcountll(a[j] ^ b[j - s]);
    if (x < best) {
      best = x;
      shift = s;
    }
  }
  return best;
}

}  // namespace

IntensityScanContext::Match IntensityScanContext::match(const Descriptor& a,
                                                        const Descriptor& b) const {
  const int R = config_.num_rings, S = config_.num_sectors;
  check_polar_descriptor(a, "isc", R, S, R + 1);
  check_polar_descriptor(b, "isc", R, S, R + 1);
  // Occupancy columns as ring bit masks.
  auto columns = [&](const Descriptor& d, int& count) {
    std::vector<std::uint64_t> col(S, 0);
    count = 0;
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < S; ++c)
        if (d.aux[r * S + c] != 0.f) {
          col[c] |= std::uint64_t{1} << r;
          ++count;
        }
    return col;
  };
  int count_a = 0, count_b = 0;
  const auto ca = columns(a, count_a), cb = columns(b, count_b);

  Match m;
  const int best_xor = best_xor_shift(ca, cb, m.shift);
  const double half = 0.5 * (count_a + count_b);
  m.geometric_similarity = half > 0 ? 1.0 - best_xor / half : 0.0;
  const auto na = column_sq_norms(a.values.data(), R, S);
  const auto nb = column_sq_norms(b.values.data(), R, S);
  const double sim =
      mean_column_cosine(a.values.data(), na.data(), b.values.data(), nb.data(), R, S, m.shift);
  m.intensity_similarity = std::isnan(sim) ? 0.0 : sim;
  return m;
}

double IntensityScanContext::similarity(const Descriptor& a, const Descriptor& b) const {
  return match(a, b).intensity_similarity;
}

std::optional<double> IntensityScanContext::relative_yaw(const Descriptor& a,
                                                         const Descriptor& b) const {
  return shift_to_yaw(match(a, b).shift, config_.num_sectors);
}

}  // namespace dsc
