#pragma once
// The fast single-scan inference path of the DSC network: no torch, no autograd, a handful of
// OpenBLAS sgemm calls and hand-written gather-max loops on contiguous float blobs. Computes the
// same function as DscNetImpl::forward (tests/model checks it to 1e-5). Immutable after
// construction, so forward() may be called from several threads at once.
//
// Exact tricks (docs/model.md):
//  * EdgeConv with a single Linear W = [W1 | W2] on (x_j - x_i, x_j):
//      W (x_j - x_i, x_j) + b = U x_j - W1 x_i + b,   U = W1 + W2,
//    so U x and W1 x are two per-node matmuls (one sgemm with [U; W1]) before the gather.
//  * LeakyReLU is monotone increasing, so max_j act(z_ij) = act(max_j z_ij) and
//      y_i = act(max_j (U x)_j - (W1 x)_i + b):
//    a layer is one N x C_in x 2C_out sgemm plus an N x k x C_out gather-max.
//  * The polar first layer (EdgeFrame::Polar) is not separable that way: its edge (i, j) is
//    c_i P_j + s_i Q_j + Z_j - q_i (model::PolarTerms), three per-node products and a
//    per-edge weighted max, N x k x 3 C_out multiply-adds.
#include <string>
#include <vector>

#include "dsc/dsc_method.hpp"
#include "fast_netvlad.hpp"
#include "graph.hpp"
#include "stage_clock.hpp"

namespace dsc::model {

class FastNet {
 public:
  // Throws dsc::Error if a weight is missing or has the wrong size for `config`.
  FastNet(const NetworkConfig& config, const NamedWeights& weights);

  // output_dim floats, unit L2 norm. With a clock, each stage's time is added to it (EdgeConv
  // layers as "euclidean 0", ..., "eigen 1"; "layout", "netvlad", "fc").
  std::vector<float> forward(const GraphInput& graph, StageClock* clock = nullptr) const;

  const NetworkConfig& config() const { return config_; }

 private:
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> uw;  // [in, 2*out] row-major: columns 0..out-1 = U^T, out..2out-1 = W1^T
    std::vector<float> bias;
    bool polar = false;  // first Euclidean layer of an EdgeFrame::Polar network
  };
  void polar_layer(const Layer& L, const float* x, const std::int32_t* knn, int k, int n, float* dst,
                   int stride) const;
  void fourier_magnitude(const float* grid, float* spectrum) const;
  void edge_branch(const std::vector<Layer>& layers, const float* x0, const std::int32_t* knn, int k,
                   int n, float* out, int out_stride, const char* const* stage_names, StageClock* clock) const;

  NetworkConfig config_;
  std::vector<Layer> euclidean_, eigen_;
  FastNetVlad netvlad_;
  std::vector<float> layout_wt_;  // [D, layout_width] (transposed layout weight), has_layout() only
  std::vector<float> layout_b_;   // [layout_width]
  std::vector<float> twiddle_cos_, twiddle_sin_;  // cos / sin(2 pi t / layout_sectors), Fourier only
  std::vector<float> fc_w_;       // [out, fc_input_dim]
  std::vector<float> fc_b_;       // [out]
};

}  // namespace dsc::model
