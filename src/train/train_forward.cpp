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

// m[b, i, c] = max_j (c_i P[b, j, c] + s_i Q[b, j, c] + Z[b, j, c]) over j in knn[b, i]: the polar
// frame's edge maximum (model::PolarTerms) without a [B, N, k, C] temporary. (c, s) are data.
class PolarGatherMax : public torch::autograd::Function<PolarGatherMax> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& P_in,
                               const torch::Tensor& Q_in, const torch::Tensor& Z_in, const torch::Tensor& c_in,
                               const torch::Tensor& s_in, const torch::Tensor& knn_in) {
    const auto P = P_in.contiguous(), Q = Q_in.contiguous(), Z = Z_in.contiguous();
    const auto cs = c_in.contiguous(), sn = s_in.contiguous();
    const auto knn = knn_in.contiguous();
    const auto B = P.size(0), N = P.size(1), C = P.size(2), k = knn.size(2);
    auto m = torch::empty({B, N, C}, P.options());
    auto source = torch::empty({B, N, C}, knn.options());
    const float *pp = P.data_ptr<float>(), *qp = Q.data_ptr<float>(), *zp = Z.data_ptr<float>();
    const float *cp = cs.data_ptr<float>(), *snp = sn.data_ptr<float>();
    const std::int64_t* kp = knn.data_ptr<std::int64_t>();
    float* mp = m.data_ptr<float>();
    std::int64_t* sp = source.data_ptr<std::int64_t>();
    at::parallel_for(0, B * N, 64, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t bi = begin; bi < end; ++bi) {
        const std::int64_t off = (bi / N) * N * C;
        const float ci = cp[bi], si = snp[bi];
        const std::int64_t* nb = kp + bi * k;
        float* mo = mp + bi * C;
        std::int64_t* so = sp + bi * C;
        for (std::int64_t j = 0; j < k; ++j) {
          const std::int64_t row = off + nb[j] * C;
          for (std::int64_t c = 0; c < C; ++c) {
            const float v = ci * pp[row + c] + si * qp[row + c] + zp[row + c];
            if (j == 0 || v > mo[c]) {
              mo[c] = v;
              so[c] = nb[j];
            }
          }
        }
      }
    });
    ctx->save_for_backward({source, cs, sn});
    ctx->saved_data["rows"] = N;
    return m;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto& source = saved[0];
    const auto& g = grad_outputs[0];
    const auto rows = ctx->saved_data["rows"].toInt();
    auto zeros = [&] { return torch::zeros({g.size(0), rows, g.size(2)}, g.options()); };
    auto gP = zeros(), gQ = zeros(), gZ = zeros();
    gP.scatter_add_(1, source, g * saved[1]);
    gQ.scatter_add_(1, source, g * saved[2]);
    gZ.scatter_add_(1, source, g);
    return {gP, gQ, gZ, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

torch::Tensor edge_conv(model::EdgeConvImpl& layer, const torch::Tensor& x, const torch::Tensor& knn) {
  if (layer.polar) {
    const model::PolarTerms t = model::polar_terms(layer, x);
    return F::leaky_relu(PolarGatherMax::apply(t.P, t.Q, t.Z, t.c, t.s, knn) - t.q,
                         F::LeakyReLUFuncOptions().negative_slope(layer.slope));
  }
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
  auto xe = net.euclidean_input(b);
  for (auto& layer : net.euclidean_layers) xe = edge_conv(*layer, xe, b.knn_euclidean);
  auto xg = b.eigen;
  for (auto& layer : net.eigen_layers) xg = edge_conv(*layer, xg, b.knn_eigen);
  return net.head(torch::cat({xe, xg}, -1), b);
}

}  // namespace dsc::train
