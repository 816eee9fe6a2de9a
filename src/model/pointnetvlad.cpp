// PointNetVLAD's LibTorch network (full builds): training, random_init and the reference forward.
// The model file and the Method's fast path: pointnetvlad_method.cpp.
#include <cmath>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "fast_pnv.hpp"
#include "module_tensors.hpp"
#include "pointnetvlad_net.hpp"

namespace dsc {

namespace F = torch::nn::functional;

namespace model {

PnvNetImpl::PnvNetImpl(const PointNetVladConfig& config) : config_(config) {
  config_.validate();
  int in = 3;
  for (std::size_t l = 0; l < config_.mlp_widths.size(); ++l) {
    mlp.push_back(register_module("mlp" + std::to_string(l), torch::nn::Linear(in, config_.mlp_widths[l])));
    in = config_.mlp_widths[l];
  }
  netvlad = register_module("netvlad", NetVlad(in, config_.netvlad_clusters));
  fc = register_module("fc", torch::nn::Linear(in * config_.netvlad_clusters, config_.output_dim));
  reset_parameters(0);
}

torch::Tensor PnvNetImpl::forward(const torch::Tensor& points) {
  if (points.dim() != 3 || points.size(2) != 3)
    throw Error("pointnetvlad network: input must be [B, N, 3]", Error::Kind::Internal);
  torch::Tensor h = points;
  for (auto& layer : mlp) h = torch::relu(layer->forward(h));
  const auto mask = torch::ones({points.size(0), points.size(1)}, torch::kBool);
  return F::normalize(fc->forward(netvlad->forward(h, mask)), F::NormalizeFuncOptions().p(2).dim(1).eps(1e-12));
}

void PnvNetImpl::reset_parameters(std::uint64_t seed) {
  reset_module_parameters(*this, seed);
  torch::NoGradGuard no_grad;
  for (auto& layer : mlp) {
    layer->weight.mul_(std::sqrt(6.0));
    layer->bias.zero_();
  }
}

std::int64_t PnvNetImpl::num_parameters() const {
  std::int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

std::string serialize_pointnetvlad(PnvNetImpl& net) { return encode_pointnetvlad(net.config(), module_tensors(net)); }

void save_pointnetvlad(const std::filesystem::path& path, PnvNetImpl& net) {
  write_file_atomic(path, serialize_pointnetvlad(net));
}

PointNetVladMethod make_pointnetvlad_method(PnvNetImpl& net) {
  return pointnetvlad_from_tensors(net.config(), module_tensors(net), "");
}

PnvNet pointnetvlad_network(const PointNetVladMethod& method) {
  PnvNet net(method.config());
  load_module_tensors(*net, pointnetvlad_tensors(method), "");
  net->eval();
  return net;
}

std::vector<std::vector<float>> torch_describe_inputs(PnvNetImpl& net, const std::vector<const float*>& inputs) {
  if (inputs.empty()) return {};
  const std::int64_t B = static_cast<std::int64_t>(inputs.size()), N = net.config().input.num_points;
  torch::NoGradGuard no_grad;
  auto x = torch::empty({B, N, 3}, torch::kFloat32);
  float* px = x.data_ptr<float>();
  for (std::int64_t b = 0; b < B; ++b) std::copy(inputs[static_cast<std::size_t>(b)], inputs[static_cast<std::size_t>(b)] + 3 * N, px + b * 3 * N);
  const auto d = net.forward(x).contiguous();
  const float* pd = d.data_ptr<float>();
  const auto D = d.size(1);
  std::vector<std::vector<float>> out(inputs.size());
  for (std::int64_t b = 0; b < B; ++b) out[static_cast<std::size_t>(b)].assign(pd + b * D, pd + (b + 1) * D);
  return out;
}

}  // namespace model

PointNetVladMethod PointNetVladMethod::random_init(std::uint64_t seed, const PointNetVladConfig& config) {
  model::PnvNet net(config);
  net->reset_parameters(seed);
  return model::make_pointnetvlad_method(*net);
}

}  // namespace dsc
