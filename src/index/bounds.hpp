#pragma once
// Internal: the quantiser and the float part of the bound pass, as inline bodies that kernels.cpp
// compiles once per instruction set (explicit dispatch, no ifunc: sanitizers and static links
// stay happy).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace dsc::index_detail {

// Rounds a non-negative double up to a float that is >= it.
inline float float_up(double v) {
  auto f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// Relative inflation of the stored quantisation errors: covers the rounding of the float bound
// arithmetic in the scan (all of it is <= a few float ulps, i.e. ~1e-7 relative).
constexpr double kErrInflate = 1.0 + 1e-6;
// Absolute slack on the float estimate of |q^ - x^|^2, relative to |q^|^2 + |x^|^2: bounds the
// cancellation error of A + X - 2 s_q s_x D evaluated in float (~4 ulps of the magnitudes).
constexpr float kSlack = 1e-5f;

// Scalar quantisation of one vector with its own scale: codes in [-127, 127].
struct Quantised {
  float scale = 1.0f;
  float err = 0.0f;    // |x - scale * code|, rounded up
  float norm2 = 0.0f;  // scale^2 |code|^2
  std::int32_t sum = 0;
};

// Round to nearest (ties to even) for |v| < 2^22 in plain float arithmetic: no libm call, and
// the loop below vectorises (without -ffast-math the compiler may not fold it away).
inline float round_nearest(float v) {
  constexpr float kShift = 12582912.0f;  // 1.5 * 2^23
  return (v + kShift) - kShift;
}

// Float arithmetic, 8 lanes of accumulators (the loops vectorise; compiled once per instruction
// set in kernels.cpp).
// The error bound stays rigorous: with u = 2^-24, each float difference x - s*c is off by at most
// u*amax + u*|diff| <= 2u*amax, i.e. by sqrt(dim)*2u*amax in L2, and the float sum of squares by
// at most dim*u relative (the sqrt halves it; we keep the whole).
__attribute__((always_inline)) inline Quantised quantise_body(const float* x, std::size_t dim,
                                                             std::int8_t* codes) {
  float m[8] = {};
  std::size_t j = 0;
  for (; j + 8 <= dim; j += 8) {
    for (std::size_t t = 0; t < 8; ++t) m[t] = std::max(m[t], std::fabs(x[j + t]));
  }
  for (; j < dim; ++j) m[0] = std::max(m[0], std::fabs(x[j]));
  float amax = 0.0f;
  for (float v : m) amax = std::max(amax, v);
  Quantised qz;
  if (amax == 0.0f) {
    std::fill(codes, codes + dim, std::int8_t{0});
    qz.scale = 1.0f;
    return qz;
  }
  const float s = amax / 127.0f;
  const float inv = 127.0f / amax;
  float e2[8] = {};
  std::int32_t c2[8] = {}, sum[8] = {};
  auto step = [&](std::size_t i, std::size_t t) {
    const float c = std::min(127.0f, std::max(-127.0f, round_nearest(x[i] * inv)));
    const auto ci = static_cast<std::int32_t>(c);
    codes[i] = static_cast<std::int8_t>(ci);
    sum[t] += ci;
    c2[t] += ci * ci;
    const float diff = x[i] - s * c;
    e2[t] += diff * diff;
  };
  for (j = 0; j + 8 <= dim; j += 8) {
    for (std::size_t t = 0; t < 8; ++t) step(j + t, t);
  }
  for (; j < dim; ++j) step(j, 0);
  double e2s = 0.0;
  std::int64_t c2s = 0;
  std::int32_t sums = 0;
  for (std::size_t t = 0; t < 8; ++t) {
    e2s += e2[t];
    c2s += c2[t];
    sums += sum[t];
  }
  qz.scale = s;
  const double bound = std::sqrt(e2s) * (1.0 + static_cast<double>(dim) * 0x1p-24) +
                       std::sqrt(static_cast<double>(dim)) * 2.0 * 0x1p-24 * amax;
  qz.err = float_up(bound * kErrInflate);
  qz.norm2 = static_cast<float>(static_cast<double>(s) * s * static_cast<double>(c2s));
  qz.sum = sums;
  return qz;
}

// d2m[j] = the float estimate of |q^ - x^|^2 minus its slack (a lower estimate), for `rows` rows
// from their dot products.
__attribute__((always_inline)) inline void bound_body(const std::int32_t* dots, const float* scale, const float* norm2, float A, float B,
    std::size_t rows, float* d2m) {
  for (std::size_t j = 0; j < rows; ++j) {
    const float mag = A + norm2[j];
    d2m[j] = mag * (1.0f - kSlack) - B * scale[j] * static_cast<float>(dots[j]);
  }
}

}  // namespace dsc::index_detail
