#pragma once
// Internal to src/features: the fast, inlinable form of segment_of() (segmentation.hpp), shared
// by segment_of/segment_indices and compute_segment_features.
//
// The reference assignment is
//   ring   = floor(lambda * Nr / Lmax)                       (clamped to Nr - 1)
//   sector = floor(theta / 2pi * Ns), theta = atan2(y, x) mapped to [0, 2pi)   (clamped to Ns - 1)
// in double precision. std::atan2 made segmentation cost ~20 ns a point, so here the azimuth
// comes from a polynomial (Abramowitz & Stegun 4.4.49, max error 1.15e-5 rad) and the ring from
// a multiplication by the precomputed Nr / Lmax; each estimate is accepted only when it lies
// farther from a bin edge than its error bound (with a 4x safety factor), else the reference
// formula decides. The bin assignment is therefore identical to the reference (tests/model
// test_fast_segmentation compares them on millions of points, next to every edge, and on real
// scans); about one point in a thousand takes the slow path.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "dsc/point_cloud.hpp"
#include "dsc/segmentation.hpp"

namespace dsc::detail {

class PolarGrid {
 public:
  explicit PolarGrid(const SegmentationConfig& c)
      : c_(c),
        sector_scale_(c.num_sectors / kTwoPi),
        sector_margin_(4.0 * kAtanPolyBound / kTwoPi * c.num_sectors + 1e-12),
        ring_scale_(c.num_rings / c.max_range),
        ring_margin_(1e-12 * c.num_rings) {}

  // fn(i, segment) for points[0..n): the same values as segment(), computed in blocks of 256:
  // four points at a time (SSE2) the float estimates and whether each is clear of every edge,
  // then the reference segment() only where it is not.
  template <class Fn>
  void for_each(const Point* points, std::size_t n, Fn&& fn) const {
    constexpr std::size_t kBlock = 256;
    alignas(16) std::int32_t seg[kBlock], ok[kBlock];
    const float Nr = static_cast<float>(c_.num_rings);
    const float sscale = static_cast<float>(sector_scale_), rscale = static_cast<float>(ring_scale_);
    // Error bounds of the float estimates in bin units (4x safety factors, see the constants).
    const float rmargin = static_cast<float>(kFloatRingRel * c_.num_rings + 1e-6);
    const float smargin = static_cast<float>(4.0 * (kAtanPolyBound + kFloatAtanSlack) / kTwoPi * c_.num_sectors +
                                             4.0 * c_.num_sectors * 1.2e-7 + 1e-6);
    const float beyond = Nr * static_cast<float>(1.0 + 4.0 * kFloatRingRel);  // clearly > Lmax
    // Below 2^24 segments the index is exact in float (the vector path relies on it).
    const bool small_grid = c_.num_segments() < (1 << 24);
    for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
      const std::size_t m = n - b0 < kBlock ? n - b0 : kBlock;
      const Point* p = points + b0;
      std::size_t i = 0;
#if defined(__SSE2__)
      if (small_grid) {
        const __m128 sign = _mm_set1_ps(-0.f), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.f);
        const __m128 vs = _mm_set1_ps(sscale), vr = _mm_set1_ps(rscale), vnr = _mm_set1_ps(Nr);
        const __m128 sm = _mm_set1_ps(smargin), rm = _mm_set1_ps(rmargin);
        const __m128 vbeyond = _mm_set1_ps(beyond), inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
        auto select = [](__m128 mask, __m128 yes, __m128 no) {
          return _mm_or_ps(_mm_and_ps(mask, yes), _mm_andnot_ps(mask, no));
        };
        for (; i + 4 <= m; i += 4) {
          // Four points at a time: transpose 4 x (x y z i) to x, y lanes.
          __m128 r0 = _mm_loadu_ps(&p[i].x), r1 = _mm_loadu_ps(&p[i + 1].x);
          __m128 r2 = _mm_loadu_ps(&p[i + 2].x), r3 = _mm_loadu_ps(&p[i + 3].x);
          _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
          const __m128 x = r0, y = r1;
          const __m128 ax = _mm_andnot_ps(sign, x), ay = _mm_andnot_ps(sign, y);
          const __m128 a = _mm_div_ps(_mm_min_ps(ax, ay), _mm_max_ps(ax, ay));
          const __m128 a2 = _mm_mul_ps(a, a);
          __m128 t = _mm_add_ps(_mm_set1_ps(-0.0851330f), _mm_mul_ps(a2, _mm_set1_ps(0.0208351f)));
          t = _mm_add_ps(_mm_set1_ps(0.1801410f), _mm_mul_ps(a2, t));
          t = _mm_add_ps(_mm_set1_ps(-0.3302995f), _mm_mul_ps(a2, t));
          t = _mm_add_ps(_mm_set1_ps(0.9998660f), _mm_mul_ps(a2, t));
          t = _mm_mul_ps(a, t);
          t = select(_mm_cmpgt_ps(ay, ax), _mm_sub_ps(_mm_set1_ps(1.57079633f), t), t);
          t = select(_mm_cmplt_ps(x, zero), _mm_sub_ps(_mm_set1_ps(3.14159265f), t), t);
          t = select(_mm_cmplt_ps(y, zero), _mm_sub_ps(_mm_set1_ps(6.28318531f), t), t);
          const __m128 u = _mm_mul_ps(t, vs);  // >= 0, so truncation is floor
          const __m128 r = _mm_mul_ps(_mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y))), vr);
          const __m128 fu = _mm_cvtepi32_ps(_mm_cvttps_epi32(u)), fr = _mm_cvtepi32_ps(_mm_cvttps_epi32(r));
          const __m128 du = _mm_sub_ps(u, fu), dr = _mm_sub_ps(r, fr);
          const __m128 sector_ok = _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(du, sm), _mm_cmplt_ps(du, _mm_sub_ps(one, sm))),
                                              _mm_and_ps(_mm_cmpneq_ps(x, zero), _mm_cmpneq_ps(y, zero)));
          const __m128 ring_ok = _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(dr, rm), _mm_cmplt_ps(dr, _mm_sub_ps(one, rm))),
                                            _mm_cmplt_ps(r, vnr));
          const __m128 inside = _mm_and_ps(sector_ok, ring_ok);
          const __m128 dropped = _mm_and_ps(_mm_cmpgt_ps(r, vbeyond), _mm_cmplt_ps(r, inf));
          const __m128 index = select(dropped, _mm_set1_ps(-1.f), _mm_add_ps(_mm_mul_ps(fu, vnr), fr));
          _mm_store_si128(reinterpret_cast<__m128i*>(seg + i), _mm_cvttps_epi32(index));
          _mm_store_si128(reinterpret_cast<__m128i*>(ok + i), _mm_castps_si128(_mm_or_ps(inside, dropped)));
        }
      }
#endif
      for (; i < m; ++i) ok[i] = 0;  // the rest takes the reference path
      for (std::size_t j = 0; j < m; ++j) fn(b0 + j, ok[j] ? seg[j] : segment(p[j].x, p[j].y));
    }
  }

  // Segment index of a point, kNoSegment beyond Lmax or non-finite.
  std::int32_t segment(float xf, float yf) const {
    const double x = xf, y = yf;
    if (!std::isfinite(x) || !std::isfinite(y)) return kNoSegment;
    const double lambda = std::sqrt(x * x + y * y);
    if (lambda > c_.max_range) return kNoSegment;
    return sector(x, y) * c_.num_rings + ring(lambda);
  }

 private:
  static constexpr double kTwoPi = 6.283185307179586476925286766559;
  static constexpr double kHalfPi = 1.5707963267948966192313216916398;
  static constexpr double kPi = 3.1415926535897932384626433832795;
  static constexpr double kAtanPolyBound = 1.2e-5;  // rad, >= the polynomial's max error
  // Extra error of evaluating it (and the octant reflections up to 2pi) in float: a few float
  // ulps of 2pi (4.8e-7 each).
  static constexpr double kFloatAtanSlack = 3e-6;
  // Relative error bound of sqrt(x^2 + y^2) * (Nr / Lmax) in float (~4 ulps), 4x safety.
  static constexpr double kFloatRingRel = 2e-6;

  static double atan_poly(double a) {  // a in [0, 1]
    const double a2 = a * a;
    return a * (0.9998660 + a2 * (-0.3302995 + a2 * (0.1801410 + a2 * (-0.0851330 + a2 * 0.0208351))));
  }

  int ring(double lambda) const {
    const double u = lambda * ring_scale_;
    const double f = std::floor(u);
    int r;
    if (u - f > ring_margin_ && u - f < 1.0 - ring_margin_) {
      r = static_cast<int>(f);
    } else {
      // Reference: multiply first, so lambda = j * Lmax / Nr gives exactly ring j.
      r = static_cast<int>(std::floor(lambda * c_.num_rings / c_.max_range));
    }
    return r >= c_.num_rings ? c_.num_rings - 1 : r;  // lambda == Lmax
  }

  int sector(double x, double y) const {
    const double ax = std::fabs(x), ay = std::fabs(y);
    if (ax > 0.0 && ay > 0.0) {
      const bool steep = ay > ax;
      double t = atan_poly(steep ? ax / ay : ay / ax);
      if (steep) t = kHalfPi - t;
      if (x < 0.0) t = kPi - t;
      if (y < 0.0) t = kTwoPi - t;  // [0, 2pi) like the reference
      const double u = t * sector_scale_;
      const double f = std::floor(u);
      if (u - f > sector_margin_ && u - f < 1.0 - sector_margin_) return static_cast<int>(f);
    }
    return exact_sector(x, y);
  }

  int exact_sector(double x, double y) const {
    double theta = std::atan2(y, x);   // (-pi, pi]
    if (theta < 0.0) theta += kTwoPi;  // [0, 2pi]
    // Divide first: theta = pi or pi/2 then gives the exact sector edge (0.5 * Ns, 0.25 * Ns).
    const int s = static_cast<int>(std::floor(theta / kTwoPi * c_.num_sectors));
    return s >= c_.num_sectors ? c_.num_sectors - 1 : s;  // theta rounded up to 2pi
  }

  SegmentationConfig c_;
  double sector_scale_, sector_margin_, ring_scale_, ring_margin_;
};

}  // namespace dsc::detail
