#include "fast_netvlad.hpp"

#include <algorithm>
#include <cmath>

#include <cblas.h>

#include "dsc/error.hpp"

namespace dsc::model {

const std::vector<float>& named_weight(const NamedWeights& w, const std::string& name, std::size_t size) {
  auto it = w.find(name);
  if (it == w.end()) throw Error("dsc model: weight '" + name + "' missing");
  if (it->second.size() != size)
    throw Error("dsc model: weight '" + name + "' has " + std::to_string(it->second.size()) + " values, expected " +
                std::to_string(size));
  return it->second;
}

std::vector<float> transposed(const std::vector<float>& m, std::size_t rows, std::size_t cols) {
  std::vector<float> t(rows * cols);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) t[c * rows + r] = m[r * cols + c];
  return t;
}

void gemm(int m, int n, int k, const float* A, const float* B, float* C, float beta) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, n, k, 1.f, A, k, B, n, beta, C, n);
}

void l2_normalize(float* v, std::size_t n) {
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) s += static_cast<double>(v[i]) * v[i];
  const float inv = 1.f / std::max(static_cast<float>(std::sqrt(s)), 1e-12f);
  for (std::size_t i = 0; i < n; ++i) v[i] *= inv;
}

FastNetVlad::FastNetVlad(int dim, int clusters, const NamedWeights& w, const std::string& prefix)
    : dim_(dim), clusters_(clusters) {
  const std::size_t D = static_cast<std::size_t>(dim_), K = static_cast<std::size_t>(clusters_);
  assign_wt_ = transposed(named_weight(w, prefix + "assign.weight", K * D), K, D);
  assign_b_ = named_weight(w, prefix + "assign.bias", K);
  centroids_ = named_weight(w, prefix + "centroids", K * D);
}

void FastNetVlad::forward(const float* X, int n, float* V) const {
  const int D = dim_, K = clusters_;
  const std::size_t KD = output_dim();
  if (n > 0) {
    // Per-thread scratch: nothing is allocated after a thread's first call of this size.
    thread_local std::vector<float> assign, mass;
    // Soft assignment A = softmax(X W^T + b) [n, K].
    assign.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(K));
    float* A = assign.data();
    for (int i = 0; i < n; ++i) std::copy(assign_b_.begin(), assign_b_.end(), A + static_cast<std::ptrdiff_t>(i) * K);
    gemm(n, K, D, X, assign_wt_.data(), A, 1.f);
    mass.assign(static_cast<std::size_t>(K), 0.f);
    for (int i = 0; i < n; ++i) {
      float* a = A + static_cast<std::ptrdiff_t>(i) * K;
      float mx = a[0];
      for (int k = 1; k < K; ++k) mx = std::max(mx, a[k]);
      float sum = 0.f;
      for (int k = 0; k < K; ++k) {
        a[k] = std::exp(a[k] - mx);
        sum += a[k];
      }
      const float inv = 1.f / sum;
      for (int k = 0; k < K; ++k) {
        a[k] *= inv;
        mass[static_cast<std::size_t>(k)] += a[k];
      }
    }
    // V = A^T X - mass * centroids  [K, D].
    cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, K, D, n, 1.f, A, K, X, D, 0.f, V, D);
    for (int k = 0; k < K; ++k)
      for (int d = 0; d < D; ++d)
        V[k * D + d] -= mass[static_cast<std::size_t>(k)] * centroids_[static_cast<std::size_t>(k * D + d)];
  } else {
    std::fill(V, V + KD, 0.f);
  }
  for (int k = 0; k < K; ++k) l2_normalize(V + static_cast<std::ptrdiff_t>(k) * D, static_cast<std::size_t>(D));
  l2_normalize(V, KD);
}

}  // namespace dsc::model
