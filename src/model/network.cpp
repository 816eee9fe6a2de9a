#include "network.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>

#include "dsc/error.hpp"

namespace dsc::model {

namespace F = torch::nn::functional;

GraphBatch collate(const std::vector<const GraphInput*>& graphs, int pad_to) {
  if (graphs.empty()) throw Error("collate: empty batch", Error::Kind::Internal);
  const int ke = graphs.front()->k_euclidean, kg = graphs.front()->k_eigen;
  bool height = false;
  for (const GraphInput* g : graphs) height = height || !g->height.empty();
  int n_max = std::max(pad_to, 1);
  for (const GraphInput* g : graphs) {
    if (g->k_euclidean != ke || g->k_eigen != kg)
      throw Error("collate: graphs of one batch must have the same k", Error::Kind::Internal);
    n_max = std::max(n_max, g->num_nodes);
    if (height && g->height.size() != static_cast<std::size_t>(g->num_nodes))
      throw Error("collate: graphs of one batch must all carry heights or none", Error::Kind::Internal);
  }
  if (pad_to > 0 && n_max > pad_to)
    throw Error("collate: a graph has more nodes than pad_to", Error::Kind::Internal);
  const std::int64_t B = static_cast<std::int64_t>(graphs.size()), N = n_max;
  GraphBatch b;
  b.euclidean = torch::zeros({B, N, 3}, torch::kFloat32);
  b.eigen = torch::zeros({B, N, 3}, torch::kFloat32);
  b.mask = torch::zeros({B, N}, torch::kBool);
  if (height) b.height = torch::zeros({B, N, 1}, torch::kFloat32);
  float* ph = height ? b.height.data_ptr<float>() : nullptr;
  b.knn_euclidean = torch::zeros({B, N, ke}, torch::kInt64);
  b.knn_eigen = torch::zeros({B, N, kg}, torch::kInt64);
  float* pe = b.euclidean.data_ptr<float>();
  float* pg = b.eigen.data_ptr<float>();
  bool* pm = b.mask.data_ptr<bool>();
  std::int64_t* qe = b.knn_euclidean.data_ptr<std::int64_t>();
  std::int64_t* qg = b.knn_eigen.data_ptr<std::int64_t>();
  for (std::int64_t s = 0; s < B; ++s) {
    const GraphInput& g = *graphs[static_cast<std::size_t>(s)];
    const std::size_t n = static_cast<std::size_t>(g.num_nodes);
    std::copy(g.euclidean.begin(), g.euclidean.begin() + static_cast<std::ptrdiff_t>(3 * n), pe + s * N * 3);
    std::copy(g.eigen.begin(), g.eigen.begin() + static_cast<std::ptrdiff_t>(3 * n), pg + s * N * 3);
    if (ph) std::copy(g.height.begin(), g.height.end(), ph + s * N);
    std::fill(pm + s * N, pm + s * N + static_cast<std::int64_t>(n), true);
    for (std::size_t i = 0; i < n * static_cast<std::size_t>(ke); ++i) qe[s * N * ke + static_cast<std::int64_t>(i)] = g.knn_euclidean[i];
    for (std::size_t i = 0; i < n * static_cast<std::size_t>(kg); ++i) qg[s * N * kg + static_cast<std::int64_t>(i)] = g.knn_eigen[i];
  }
  return b;
}

GraphBatch collate(const std::vector<GraphInput>& graphs, int pad_to) {
  std::vector<const GraphInput*> p;
  p.reserve(graphs.size());
  for (const auto& g : graphs) p.push_back(&g);
  return collate(p, pad_to);
}

// ---------------------------------------------------------------------------------------------
EdgeConvImpl::EdgeConvImpl(int in_dim, int out_dim, float slope_, bool polar_) : slope(slope_), polar(polar_) {
  if (polar && in_dim < 3) throw Error("EdgeConv: the polar frame needs (x, y, z, ...) input", Error::Kind::Internal);
  linear = register_module("linear", torch::nn::Linear(2 * in_dim, out_dim));
}

namespace {
// (cos, sin) of each node's azimuth, [B, N, 1] each; (1, 0) on the z axis.
std::pair<torch::Tensor, torch::Tensor> azimuth_cos_sin(const torch::Tensor& x) {
  auto px = x.narrow(2, 0, 1), py = x.narrow(2, 1, 1);
  auto r = torch::sqrt(px * px + py * py);
  auto on_axis = r < 1e-12f;
  auto inv = 1.f / r.clamp_min(1e-12f);
  return {torch::where(on_axis, torch::ones_like(r), px * inv), torch::where(on_axis, torch::zeros_like(r), py * inv)};
}
// R_i v for v [B, N, k, C] (or [B, N, C] with c, s [B, N, 1]), C >= 3:
// (c vx + s vy, -s vx + c vy, vz, ...): the channels after x, y are not turned.
torch::Tensor rotate_into_polar(const torch::Tensor& v, const torch::Tensor& c, const torch::Tensor& s) {
  const auto d = v.dim() - 1;
  auto vx = v.narrow(d, 0, 1), vy = v.narrow(d, 1, 1), rest = v.narrow(d, 2, v.size(d) - 2);
  return torch::cat({c * vx + s * vy, c * vy - s * vx, rest}, d);
}
}  // namespace

PolarTerms polar_terms(const EdgeConvImpl& layer, const torch::Tensor& x) {
  const auto& W = layer.linear->weight;  // [C, 2 C_in]
  const auto cin = x.size(2);
  auto W1 = W.narrow(1, 0, cin);
  auto U = W1 + W.narrow(1, cin, cin);
  PolarTerms t;
  {
    torch::NoGradGuard no_grad;
    std::tie(t.c, t.s) = azimuth_cos_sin(x);
  }
  auto px = x.narrow(2, 0, 1), py = x.narrow(2, 1, 1);
  auto Ux = U.select(1, 0), Uy = U.select(1, 1);  // [C]
  t.P = px * Ux + py * Uy;
  t.Q = py * Ux - px * Uy;
  t.Z = torch::matmul(x.narrow(2, 2, cin - 2), U.narrow(1, 2, cin - 2).t());  // z (and height), not turned
  t.q = torch::matmul(rotate_into_polar(x, t.c, t.s), W1.t()) - layer.linear->bias;
  return t;
}

namespace {
// rows[b, i*k + j, :] = x[b, knn[b, i, j], :]  ->  [B, N, k, C]
torch::Tensor gather_neighbours(const torch::Tensor& x, const torch::Tensor& knn) {
  const auto B = x.size(0), N = x.size(1), C = x.size(2), k = knn.size(2);
  auto idx = knn.reshape({B, N * k, 1}).expand({B, N * k, C});
  return x.gather(1, idx).reshape({B, N, k, C});
}
}  // namespace

torch::Tensor EdgeConvImpl::forward(const torch::Tensor& x, const torch::Tensor& knn) {
  const auto act = F::LeakyReLUFuncOptions().negative_slope(slope);
  if (polar) {
    const PolarTerms t = polar_terms(*this, x);
    auto z = t.c.unsqueeze(2) * gather_neighbours(t.P, knn) + t.s.unsqueeze(2) * gather_neighbours(t.Q, knn) +
             gather_neighbours(t.Z, knn) - t.q.unsqueeze(2);
    return F::leaky_relu(z, act).amax(2);
  }
  const auto cin = x.size(2);
  const auto& W = linear->weight;  // [C_out, 2 C_in]
  auto W1 = W.narrow(1, 0, cin);
  auto U = W1 + W.narrow(1, cin, cin);
  auto p = torch::matmul(x, U.t());                    // U x_j, per node
  auto q = torch::matmul(x, W1.t()) - linear->bias;    // W1 x_i - b, per node
  auto z = gather_neighbours(p, knn) - q.unsqueeze(2);  // [B, N, k, C_out]
  return F::leaky_relu(z, F::LeakyReLUFuncOptions().negative_slope(slope)).amax(2);
}

torch::Tensor EdgeConvImpl::forward_reference(const torch::Tensor& x, const torch::Tensor& knn) {
  auto xj = gather_neighbours(x, knn);
  auto xi = x.unsqueeze(2).expand_as(xj);
  auto edge = torch::cat({xj - xi, xj}, -1);
  if (polar) {
    auto [c, s] = azimuth_cos_sin(x);
    c = c.unsqueeze(2);
    s = s.unsqueeze(2);
    edge = torch::cat({rotate_into_polar(xj - xi, c, s), rotate_into_polar(xj, c, s)}, -1);
  }
  return F::leaky_relu(linear->forward(edge), F::LeakyReLUFuncOptions().negative_slope(slope)).amax(2);
}

// ---------------------------------------------------------------------------------------------
NetVladImpl::NetVladImpl(int dim, int clusters) {
  assign = register_module("assign", torch::nn::Linear(dim, clusters));
  centroids = register_parameter("centroids", torch::zeros({clusters, dim}));
}

torch::Tensor NetVladImpl::forward(const torch::Tensor& x, const torch::Tensor& mask) {
  const auto B = x.size(0);
  auto a = torch::softmax(assign->forward(x), -1) * mask.unsqueeze(-1).to(x.dtype());  // [B, N, K]
  auto vlad = torch::matmul(a.transpose(1, 2), x) - a.sum(1).unsqueeze(-1) * centroids.unsqueeze(0);
  vlad = F::normalize(vlad, F::NormalizeFuncOptions().p(2).dim(2).eps(1e-12));
  vlad = vlad.reshape({B, -1});
  return F::normalize(vlad, F::NormalizeFuncOptions().p(2).dim(1).eps(1e-12));
}

// ---------------------------------------------------------------------------------------------
torch::Tensor layout_cells(const GraphBatch& b, const NetworkConfig& config) {
  const auto e = b.euclidean.contiguous();
  const auto m = b.mask.contiguous();
  const auto B = m.size(0), N = m.size(1);
  auto cells = torch::full({B, N}, -1, torch::kInt64);
  const float* pe = e.data_ptr<float>();
  const bool* pm = m.data_ptr<bool>();
  std::int64_t* pc = cells.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < B * N; ++i)
    if (pm[i]) pc[i] = layout_cell(pe[3 * i], pe[3 * i + 1], config);
  return cells;
}

namespace {
class LayoutMax : public torch::autograd::Function<LayoutMax> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& h_in,
                               const torch::Tensor& cells_in, std::int64_t num_cells) {
    const auto h = h_in.contiguous();
    const auto cells = cells_in.contiguous();
    const auto B = h.size(0), N = h.size(1), C = h.size(2), M = num_cells;
    auto out = torch::zeros({B, M, C}, h.options());
    auto source = torch::full({B, M, C}, -1, cells.options());
    const float* ph = h.data_ptr<float>();
    const std::int64_t* pc = cells.data_ptr<std::int64_t>();
    float* po = out.data_ptr<float>();
    std::int64_t* ps = source.data_ptr<std::int64_t>();
    for (std::int64_t b = 0; b < B; ++b)
      for (std::int64_t i = 0; i < N; ++i) {
        const std::int64_t cell = pc[b * N + i];
        if (cell < 0) continue;
        if (cell >= M) throw Error("layout_pool: cell index out of range", Error::Kind::Internal);
        const float* row = ph + (b * N + i) * C;
        float* o = po + (b * M + cell) * C;
        std::int64_t* so = ps + (b * M + cell) * C;
        for (std::int64_t c = 0; c < C; ++c)
          if (so[c] < 0 || row[c] > o[c]) {
            o[c] = row[c];
            so[c] = i;
          }
      }
    ctx->save_for_backward({source});
    ctx->saved_data["rows"] = N;
    return out.reshape({B, M * C});
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grad_outputs) {
    const auto source = ctx->get_saved_variables()[0];  // [B, M, C]
    const auto B = source.size(0), M = source.size(1), C = source.size(2);
    const auto N = ctx->saved_data["rows"].toInt();
    const auto g = grad_outputs[0].reshape({B, M, C}).contiguous();
    auto grad_h = torch::zeros({B, N, C}, g.options());
    const float* pg = g.data_ptr<float>();
    const std::int64_t* ps = source.data_ptr<std::int64_t>();
    float* ph = grad_h.data_ptr<float>();
    for (std::int64_t b = 0; b < B; ++b)
      for (std::int64_t m = 0; m < M; ++m)
        for (std::int64_t c = 0; c < C; ++c) {
          const std::int64_t at = (b * M + m) * C + c;
          if (ps[at] >= 0) ph[(b * N + ps[at]) * C + c] += pg[at];
        }
    return {grad_h, torch::Tensor(), torch::Tensor()};
  }
};
}  // namespace

torch::Tensor layout_pool(const torch::Tensor& h, const torch::Tensor& cells, int num_cells) {
  return LayoutMax::apply(h, cells, static_cast<std::int64_t>(num_cells));
}

torch::Tensor fourier_magnitude(const torch::Tensor& grid, const NetworkConfig& config) {
  const auto B = grid.size(0);
  const std::int64_t S = config.layout_sectors, R = config.layout_rings, C = config.layout_width;
  // Cells are sector-major (model::layout_cell): [B, S, R, C]; real DFT along the sectors.
  auto spec = torch::fft::rfft(grid.reshape({B, S, R, C}), S, 1);  // [B, S/2+1, R, C] complex
  auto re = torch::real(spec), im = torch::imag(spec);
  auto magnitude = torch::sqrt(re * re + im * im + kFourierEpsilon).reshape({B, -1});
  const std::int64_t P = config.phase_frequencies();
  if (P == 0 || R < 2) return magnitude;
  // LayoutReadout::FourierPhase: p = a conj(b) for ring pairs (r, r + 1), frequencies 1 .. P.
  auto rp = re.narrow(1, 1, P), ip = im.narrow(1, 1, P);
  auto ar = rp.narrow(2, 0, R - 1), ai = ip.narrow(2, 0, R - 1), br = rp.narrow(2, 1, R - 1), bi = ip.narrow(2, 1, R - 1);
  auto pr = ar * br + ai * bi, pi = ai * br - ar * bi;
  auto scale = torch::rsqrt(torch::sqrt(pr * pr + pi * pi + kPhaseEpsilon));
  return torch::cat({magnitude, (pr * scale).reshape({B, -1}), (pi * scale).reshape({B, -1})}, 1);
}

// ---------------------------------------------------------------------------------------------
DscNetImpl::DscNetImpl(const NetworkConfig& config) : config_(config) {
  config_.validate();
  int in = config_.euclidean_input_dim();
  for (std::size_t l = 0; l < config_.euclidean_widths.size(); ++l) {
    const bool polar = l == 0 && config_.euclidean_frame == EdgeFrame::Polar;
    euclidean_layers.push_back(register_module(
        "euclidean" + std::to_string(l), EdgeConv(in, config_.euclidean_widths[l], config_.leaky_relu_slope, polar)));
    in = config_.euclidean_widths[l];
  }
  in = 3;
  for (std::size_t l = 0; l < config_.eigen_widths.size(); ++l) {
    eigen_layers.push_back(register_module("eigen" + std::to_string(l),
                                           EdgeConv(in, config_.eigen_widths[l], config_.leaky_relu_slope)));
    in = config_.eigen_widths[l];
  }
  const int D = config_.node_feature_dim();
  netvlad = register_module("netvlad", NetVlad(D, config_.netvlad_clusters));
  if (config_.has_layout()) layout = register_module("layout", torch::nn::Linear(D, config_.layout_width));
  fc = register_module("fc", torch::nn::Linear(config_.fc_input_dim(), config_.output_dim));
  reset_parameters(0);
}

torch::Tensor DscNetImpl::euclidean_input(const GraphBatch& b) const {
  if (!config_.has_max_height()) return b.euclidean;
  if (b.height.defined()) return torch::cat({b.euclidean, b.height}, -1);
  // A batch of scans without a single node (all-empty scans) carries no heights: any value works.
  if (b.mask.any().item<bool>()) throw Error("dsc network: the batch has no segment heights", Error::Kind::Internal);
  return torch::cat({b.euclidean, torch::zeros_like(b.euclidean.narrow(2, 0, 1))}, -1);
}

torch::Tensor DscNetImpl::forward_impl(const GraphBatch& b, bool reference) {
  auto xe = euclidean_input(b);
  for (auto& layer : euclidean_layers)
    xe = reference ? layer->forward_reference(xe, b.knn_euclidean) : layer->forward(xe, b.knn_euclidean);
  auto xg = b.eigen;
  for (auto& layer : eigen_layers)
    xg = reference ? layer->forward_reference(xg, b.knn_eigen) : layer->forward(xg, b.knn_eigen);
  return head(torch::cat({xe, xg}, -1), b);
}

torch::Tensor DscNetImpl::head(const torch::Tensor& nodes, const GraphBatch& b) {
  const auto unit = F::NormalizeFuncOptions().p(2).dim(1).eps(1e-12);
  auto v = netvlad->forward(nodes, b.mask);
  if (config_.has_layout()) {
    auto h = F::leaky_relu(layout->forward(nodes), F::LeakyReLUFuncOptions().negative_slope(config_.leaky_relu_slope));
    auto l = layout_pool(h, layout_cells(b, config_), config_.layout_cells());
    if (config_.fourier_readout()) l = fourier_magnitude(l, config_);
    v = torch::cat({v, F::normalize(l, unit)}, 1);
  }
  return F::normalize(fc->forward(v), unit);
}

torch::Tensor DscNetImpl::forward(const GraphBatch& batch) { return forward_impl(batch, false); }
torch::Tensor DscNetImpl::forward_reference(const GraphBatch& batch) { return forward_impl(batch, true); }

void DscNetImpl::reset_parameters(std::uint64_t seed) { reset_module_parameters(*this, seed); }

void reset_module_parameters(torch::nn::Module& module, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  torch::NoGradGuard no_grad;
  const auto params = module.named_parameters(true);
  for (const auto& item : params) {
    const std::string& name = item.key();
    torch::Tensor p = item.value();
    // fan_in: a weight's (and the centres') second dimension; a bias takes its weight's.
    std::int64_t fan_in = 1;
    if (p.dim() == 2) {
      fan_in = p.size(1);
    } else {
      const std::string base = name.substr(0, name.size() - std::string("bias").size());
      fan_in = params[base + "weight"].size(1);
    }
    const float bound = static_cast<float>(1.0 / std::sqrt(static_cast<double>(fan_in)));
    auto t = p.contiguous();
    float* d = t.data_ptr<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) {
      const float u = static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);  // [0, 1), 24 bits
      d[i] = (2.f * u - 1.f) * bound;
    }
    p.copy_(t);
  }
}

std::int64_t DscNetImpl::num_parameters() const {
  std::int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

}  // namespace dsc::model
