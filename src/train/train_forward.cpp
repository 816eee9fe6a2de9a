#include "train_forward.hpp"

#include <ATen/Parallel.h>

namespace dsc::train {

namespace {

namespace F = torch::nn::functional;

class GatherMax : public torch::autograd::Function<GatherMax> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& p_in,
                               const torch::Tensor& knn_in) {
    // One pass over the neighbour rows, no [B, N, k, C] temporary.
    const auto p = p_in.contiguous();
    const auto knn = knn_in.contiguous();
    const auto B = p.size(0), N = p.size(1), C = p.size(2), k = knn.size(2);
    auto m = torch::empty({B, N, C}, p.options());
    auto source = torch::empty({B, N, C}, knn.options());
    const float* pp = p.data_ptr<float>();
    const std::int64_t* kp = knn.data_ptr<std::int64_t>();
    float* mp = m.data_ptr<float>();
    std::int64_t* sp = source.data_ptr<std::int64_t>();
    at::parallel_for(0, B * N, 64, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t bi = begin; bi < end; ++bi) {
        const std::int64_t b = bi / N;
        const float* base = pp + b * N * C;
        const std::int64_t* nb = kp + bi * k;
        float* mo = mp + bi * C;
        std::int64_t* so = sp + bi * C;
        const float* r0 = base + nb[0] * C;
        for (std::int64_t c = 0; c < C; ++c) {
          mo[c] = r0[c];
          so[c] = nb[0];
        }
        for (std::int64_t j = 1; j < k; ++j) {
          const float* r = base + nb[j] * C;
          for (std::int64_t c = 0; c < C; ++c)
            if (r[c] > mo[c]) {
              mo[c] = r[c];
              so[c] = nb[j];
            }
        }
      }
    });
    ctx->save_for_backward({source});
    ctx->saved_data["rows"] = N;
    return m;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grad_outputs) {
    const auto source = ctx->get_saved_variables()[0];
    const auto& g = grad_outputs[0];
    const auto rows = ctx->saved_data["rows"].toInt();
    auto grad_p = torch::zeros({g.size(0), rows, g.size(2)}, g.options());
    grad_p.scatter_add_(1, source, g);
    return {grad_p, torch::Tensor()};
  }
};

torch::Tensor edge_conv(model::EdgeConvImpl& layer, const torch::Tensor& x, const torch::Tensor& knn) {
  const auto cin = x.size(2);
  const auto& W = layer.linear->weight;  // [C_out, 2 C_in] on (x_j - x_i, x_j)
  const auto W1 = W.narrow(1, 0, cin);
  const auto U = W1 + W.narrow(1, cin, cin);
  const auto p = torch::matmul(x, U.t());                  // U x_j
  const auto q = torch::matmul(x, W1.t()) - layer.linear->bias;  // W1 x_i - b
  return F::leaky_relu(gather_max(p, knn) - q, F::LeakyReLUFuncOptions().negative_slope(layer.slope));
}

}  // namespace

torch::Tensor gather_max(const torch::Tensor& p, const torch::Tensor& knn) { return GatherMax::apply(p, knn); }

torch::Tensor train_forward(model::DscNetImpl& net, const model::GraphBatch& b) {
  auto xe = b.euclidean;
  for (auto& layer : net.euclidean_layers) xe = edge_conv(*layer, xe, b.knn_euclidean);
  auto xg = b.eigen;
  for (auto& layer : net.eigen_layers) xg = edge_conv(*layer, xg, b.knn_eigen);
  auto v = net.netvlad->forward(torch::cat({xe, xg}, -1), b.mask);
  return F::normalize(net.fc->forward(v), F::NormalizeFuncOptions().p(2).dim(1).eps(1e-12));
}

}  // namespace dsc::train
