#pragma once
// What the torch-free fast paths share (internal to src/model): weights by name, row-major sgemm,
// L2 normalisation and NetVLAD. FastNet (DSC) and FastPnv (PointNetVLAD) are built on them.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace dsc::model {

// Weights by parameter name (as a torch module's named_parameters()), row-major, torch shapes.
using NamedWeights = std::map<std::string, std::vector<float>>;

// The weight `name`, which must hold `size` values; dsc::Error naming it when it is missing or of
// another size.
const std::vector<float>& named_weight(const NamedWeights& w, const std::string& name, std::size_t size);
// A [rows, cols] row-major matrix transposed to [cols, rows].
std::vector<float> transposed(const std::vector<float>& m, std::size_t rows, std::size_t cols);
// Row-major C[m x n] = A[m x k] * B[k x n] (+ C when beta = 1).
void gemm(int m, int n, int k, const float* A, const float* B, float* C, float beta = 0.f);
// v / max(|v|, 1e-12), in place (torch's F::normalize with eps 1e-12).
void l2_normalize(float* v, std::size_t n);

// NetVLAD as NetVladImpl::forward with every node valid: soft assignment softmax(W x + b) over K
// clusters, residual sums A^T X - (sum_i a_i) c per cluster, each cluster's row L2-normalised,
// then the flattened [K, D] (cluster-major) L2-normalised. Immutable; forward() is thread-safe.
class FastNetVlad {
 public:
  FastNetVlad() = default;
  // From `prefix` + "assign.weight" [K, D], "assign.bias" [K] and "centroids" [K, D].
  FastNetVlad(int dim, int clusters, const NamedWeights& w, const std::string& prefix);

  // X [n, D] row-major -> V [K * D]. With n = 0, V is set to 0.
  void forward(const float* X, int n, float* V) const;

  int dim() const { return dim_; }
  int clusters() const { return clusters_; }
  std::size_t output_dim() const { return static_cast<std::size_t>(dim_) * static_cast<std::size_t>(clusters_); }

 private:
  int dim_ = 0, clusters_ = 0;
  std::vector<float> assign_wt_;  // [D, K] (transposed assign weight)
  std::vector<float> assign_b_;   // [K]
  std::vector<float> centroids_;  // [K, D]
};

}  // namespace dsc::model
