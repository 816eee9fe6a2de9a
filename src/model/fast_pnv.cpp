#include "fast_pnv.hpp"

#include <algorithm>

#include <cblas.h>

namespace dsc::model {

FastPnv::FastPnv(const PointNetVladConfig& config, const NamedWeights& w) : config_(config) {
  config_.validate();
  openblas_set_num_threads(1);  // callers describe several scans at once (FastNet's reason)
  int in = 3;
  for (std::size_t l = 0; l < config_.mlp_widths.size(); ++l) {
    Layer L;
    L.in = in;
    L.out = config_.mlp_widths[l];
    const std::string name = "mlp" + std::to_string(l) + ".";
    const std::size_t rows = static_cast<std::size_t>(L.out), cols = static_cast<std::size_t>(L.in);
    L.wt = transposed(named_weight(w, name + "weight", rows * cols), rows, cols);  // [out, in] -> [in, out]
    L.bias = named_weight(w, name + "bias", rows);
    mlp_.push_back(std::move(L));
    in = config_.mlp_widths[l];
  }
  netvlad_ = FastNetVlad(in, config_.netvlad_clusters, w, "netvlad.");
  const std::size_t out = static_cast<std::size_t>(config_.output_dim);
  fc_w_ = named_weight(w, "fc.weight", out * netvlad_.output_dim());
  fc_b_ = named_weight(w, "fc.bias", out);
}

std::vector<float> FastPnv::forward(const float* points) const {
  // Per-thread scratch: nothing is allocated after a thread's first call but the result.
  thread_local std::vector<float> ping, pong, vlad;
  const int n = config_.input.num_points;
  const float* x = points;
  for (std::size_t l = 0; l < mlp_.size(); ++l) {
    const Layer& L = mlp_[l];
    std::vector<float>& h = l % 2 == 0 ? ping : pong;
    h.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(L.out));
    float* H = h.data();
    for (int i = 0; i < n; ++i) std::copy(L.bias.begin(), L.bias.end(), H + static_cast<std::ptrdiff_t>(i) * L.out);
    gemm(n, L.out, L.in, x, L.wt.data(), H, 1.f);  // x W^T + b
    for (float& v : h) v = v > 0.f ? v : 0.f;     // ReLU
    x = H;
  }
  vlad.resize(netvlad_.output_dim());
  netvlad_.forward(x, n, vlad.data());
  std::vector<float> out(fc_b_);
  const int fc_in = static_cast<int>(vlad.size());
  cblas_sgemv(CblasRowMajor, CblasNoTrans, config_.output_dim, fc_in, 1.f, fc_w_.data(), fc_in, vlad.data(), 1, 1.f,
              out.data(), 1);
  l2_normalize(out.data(), out.size());
  return out;
}

}  // namespace dsc::model
