#pragma once
// Internal: the parts Scan Context and Intensity Scan Context share (rings x sectors images,
// row-major, ring r sector c at r * S + c).
#include <cmath>
#include <limits>
#include <vector>

#include "dsc/method.hpp"
#include "polar.hpp"

namespace dsc::baselines_detail {

inline std::vector<float> row_means(const std::vector<float>& image, int R, int S) {
  std::vector<float> out(R);
  for (int r = 0; r < R; ++r) {
    double sum = 0.0;
    for (int c = 0; c < S; ++c) sum += image[r * S + c];
    out[r] = static_cast<float>(sum / S);
  }
  return out;
}

// Column means (S values) then column L2 norms (S values).
inline std::vector<float> column_means_and_norms(const std::vector<float>& image, int R, int S) {
  std::vector<double> sum(S, 0.0), sq(S, 0.0);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < S; ++c) {
      const double v = image[r * S + c];
      sum[c] += v;
      sq[c] += v * v;
    }
  std::vector<float> out(2 * S);
  for (int c = 0; c < S; ++c) {
    out[c] = static_cast<float>(sum[c] / R);
    out[S + c] = static_cast<float>(std::sqrt(sq[c]));
  }
  return out;
}

// Scan Context's values/key/aux from d.values: key = ring key, aux = sector key + column norms.
inline void finish_polar_descriptor(Descriptor& d, int R, int S) {
  d.key = row_means(d.values, R, S);
  d.aux = column_means_and_norms(d.values, R, S);
}

// Squared column norms in double (exact enough that a column's cosine with itself is 1).
inline std::vector<double> column_sq_norms(const float* image, int R, int S) {
  std::vector<double> sq(S, 0.0);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < S; ++c) sq[c] += double(image[r * S + c]) * double(image[r * S + c]);
  return sq;
}

// Mean over columns j of cos(column j of A, column (j - s) mod S of B), skipping the columns
// whose norm is zero in either image; NaN where every column is skipped. na / nb: squared
// column norms (column_sq_norms).
inline double mean_column_cosine(const float* A, const double* na, const float* B,
                                 const double* nb, int R, int S, int s) {
  std::vector<double> dots(S, 0.0);
  for (int r = 0; r < R; ++r) {
    const float* ar = A + r * S;
    const float* br = B + r * S;
    for (int j = 0; j < s; ++j) dots[j] += double(ar[j]) * double(br[j - s + S]);
    for (int j = s; j < S; ++j) dots[j] += double(ar[j]) * double(br[j - s]);
  }
  double sum = 0.0;
  int count = 0;
  for (int j = 0; j < S; ++j) {
    const int jb = j >= s ? j - s : j - s + S;
    if (na[j] == 0.0 || nb[jb] == 0.0) continue;
    sum += dots[j] / std::sqrt(na[j] * nb[jb]);
    ++count;
  }
  return count ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

inline void check_polar_descriptor(const Descriptor& d, const char* method, int R, int S,
                                   int aux_per_column_blocks) {
  check_shape(d, method, static_cast<std::uint32_t>(R), static_cast<std::uint32_t>(S),
              static_cast<std::size_t>(R) * S, static_cast<std::size_t>(R),
              static_cast<std::size_t>(aux_per_column_blocks) * S);
}

}  // namespace dsc::baselines_detail
