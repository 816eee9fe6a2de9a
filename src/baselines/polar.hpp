#pragma once
// Internal helpers of the baselines: polar binning with Scan Context's index rules, a fast
// azimuth, shift/yaw conversion, descriptor shape checks, bit packing into floats.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "dsc/error.hpp"
#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::baselines_detail {

constexpr float kPiF = 3.14159265358979323846f;
constexpr double kPi = 3.14159265358979323846;

// atan2(y, x) mapped to [0, 2 pi]; branch-free, max abs error about 1e-5 rad (tested). (0, 0)
// gives 0; -0.0 counts as non-negative, as in Scan Context's quadrant rules.
inline float fast_azimuth(float x, float y) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  const float a = mn / std::max(mx, std::numeric_limits<float>::min());
  const float s = a * a;
  // Odd minimax polynomial for atan on [0, 1].
  float r = (((((-0.01172120f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s -
              0.33262347f) * s + 0.99997726f) * a;
  r = ay > ax ? 0.5f * kPiF - r : r;
  r = x < 0.f ? kPiF - r : r;
  r = y < 0.f ? 2.f * kPiF - r : r;
  return r;
}

// Scan Context's azimuth in degrees, [0, 360): its quadrant rules on atan(y / x), float in and out.
inline float reference_azimuth_deg(float x, float y) {
  constexpr double k = 180.0 / kPi;
  if (x == 0.f && y == 0.f) return 0.f;
  if (x >= 0.f && y >= 0.f) return static_cast<float>(k * std::atan(static_cast<double>(y / x)));
  if (x < 0.f && y >= 0.f) return static_cast<float>(180.0 - k * std::atan(static_cast<double>(y / -x)));
  if (x < 0.f && y < 0.f) return static_cast<float>(180.0 + k * std::atan(static_cast<double>(y / x)));
  return static_cast<float>(360.0 - k * std::atan(static_cast<double>(-y / x)));
}

// ceil(t) for t >= 0 without the libm call (vectorisable).
inline int ceil_pos(float t) {
  const int k = static_cast<int>(t);
  return k + (static_cast<float>(k) < t ? 1 : 0);
}
inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

// The polar grid of Scan Context: ring = ceil(range / max * rings) and sector =
// ceil(azimuth / 360 * sectors), both 1-based and clamped to [1, n], then -1; points whose x-y
// range exceeds max_radius are dropped (range == max_radius is kept, in the last ring).
class PolarGrid {
 public:
  PolarGrid(int rings, int sectors, double max_radius)
      : rings_(rings), sectors_(sectors), max_radius_(max_radius),
        max_radius_f_(static_cast<float>(max_radius)),
        ring_scale_(static_cast<float>(rings / max_radius)),
        sector_scale_(static_cast<float>(sectors / (2.0 * kPi))) {}

  int rings() const { return rings_; }
  int sectors() const { return sectors_; }

  // Bin index ring * sectors + sector, -1 when out of range. Exact reference arithmetic.
  int exact_bin(float x, float y) const {
    const float r = std::sqrt(x * x + y * y);
    if (!(static_cast<double>(r) <= max_radius_)) return -1;  // NaN too
    const float az = reference_azimuth_deg(x, y);
    const int ring = clampi(static_cast<int>(std::ceil((r / max_radius_) * rings_)), 1, rings_);
    const int sector = clampi(static_cast<int>(std::ceil((az / 360.0) * sectors_)), 1, sectors_);
    return (ring - 1) * sectors_ + (sector - 1);
  }

  // Calls f(bin, point) for every point inside the grid. A fast path (float range, polynomial
  // azimuth) decides every point that is not within kEdge of a bin edge (in bin units, about
  // 100x the fast azimuth's error); those few are binned with exact_bin().
  template <class F>
  void for_each(const PointCloud& cloud, F&& f) const {
    int code[kBlock];
    const Point* pts = cloud.points.data();
    const std::size_t n = cloud.points.size();
    for (std::size_t base = 0; base < n; base += kBlock) {
      const int m = static_cast<int>(std::min<std::size_t>(kBlock, n - base));
      const Point* p = pts + base;
      fast_codes(p, m, code);
      for (int i = 0; i < m; ++i) {
        int bin = code[i];
        if (bin == kNearEdge) bin = exact_bin(p[i].x, p[i].y);
        if (bin >= 0) f(bin, p[i]);
      }
    }
  }

  static constexpr int kBlock = 256;
  static constexpr float kEdge = 1e-3f;
  static constexpr int kOut = -1, kNearEdge = -2;

  // code[i] = the bin of p[i], kOut, or kNearEdge (m <= kBlock). Vectorised, with AVX2 /
  // AVX-512 clones chosen at run time where the compiler supports it (polar.cpp).
  void fast_codes(const Point* p, int m, int* code) const;

 private:
  int rings_, sectors_;
  double max_radius_;
  float max_radius_f_, ring_scale_, sector_scale_;
};

// Shift s of n columns as a yaw in radians wrapped to (-pi, pi].
inline double shift_to_yaw(int shift, int n) {
  double deg = 360.0 * shift / n;
  while (deg > 180.0) deg -= 360.0;
  while (deg <= -180.0) deg += 360.0;
  return deg * kPi / 180.0;
}

inline int wrap(int i, int n) { return ((i % n) + n) % n; }

// The smallest dist(s) over `shifts`, tried in order (ties keep the earlier), and its shift.
// dist returns NaN where a shift has no evidence; {1.0, 0} where no shift has any.
template <class F>
std::pair<double, int> best_shift(const std::vector<int>& shifts, F&& dist) {
  double best = std::numeric_limits<double>::infinity();
  int arg = 0;
  for (int s : shifts) {
    const double d = dist(s);
    if (d < best) {  // false for NaN
      best = d;
      arg = s;
    }
  }
  if (best == std::numeric_limits<double>::infinity()) return {1.0, 0};
  return {best, arg};
}

// Throws unless d has the shape `method` makes.
inline void check_shape(const Descriptor& d, const char* method, std::uint32_t rows,
                        std::uint32_t cols, std::size_t values, std::size_t key,
                        std::size_t aux) {
  if (d.rows != rows || d.cols != cols || d.values.size() != values || d.key.size() != key ||
      d.aux.size() != aux) {
    throw Error(std::string(method) + ": descriptor of shape " + std::to_string(d.rows) + "x" +
                std::to_string(d.cols) + " (values " + std::to_string(d.values.size()) +
                ", key " + std::to_string(d.key.size()) + ", aux " +
                std::to_string(d.aux.size()) + ") does not fit this configuration (expected " +
                std::to_string(rows) + "x" + std::to_string(cols) + ", values " +
                std::to_string(values) + ", key " + std::to_string(key) + ", aux " +
                std::to_string(aux) + ")");
  }
}

// Function multi-versioning for the hot vector loops: the best of AVX-512 / AVX2 / baseline
// x86-64 is picked when the library loads. IEEE results are the same in every clone (the
// library is built with -ffp-contract=off and without fast-math).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__)
#define DSC_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
// The POPCNT instruction (every x86-64 CPU since 2008) instead of libgcc's table popcount.
#define DSC_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define DSC_VECTOR_CLONES
#define DSC_POPCNT_CLONES
#endif

inline int popcount64(std::uint64_t v) { return __builtin_popcountll(v); }

}  // namespace dsc::baselines_detail
