// PointNetVLAD: the network, its model file and the Method (LibTorch).
#include <cmath>
#include <cstdlib>

#include "dsc/atomic_file.hpp"
#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/resources.hpp"
#include "module_tensors.hpp"
#include "pointnetvlad_net.hpp"
#include "tensor_file.hpp"

namespace dsc {

namespace F = torch::nn::functional;

namespace {

constexpr model::TensorFileFormat kFormat{{'D', 'S', 'C', 'P', 'N', 'V', 'L', 'D'},
                                          PointNetVladConfig::kFormatVersion, "PointNetVLAD model file"};
constexpr std::int64_t kMaxWeights = std::int64_t{1} << 28;

nlohmann::json to_json(const PointNetVladConfig& c) {
  return {{"num_points", c.input.num_points},       {"max_range", c.input.max_range},
          {"min_range", c.input.min_range},         {"ground_cell", c.input.ground_cell},
          {"ground_clearance", c.input.ground_clearance}, {"sample_seed", c.input.seed},
          {"mlp_widths", c.mlp_widths},             {"netvlad_clusters", c.netvlad_clusters},
          {"output_dim", c.output_dim}};
}

PointNetVladConfig from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("pointnetvlad config: not a JSON object");
  PointNetVladConfig c;
  const auto number = [&](const char* key, double lo, double hi) {
    const auto& v = j.at(key);
    if (!v.is_number() || !(v.get<double>() >= lo && v.get<double>() <= hi))
      throw Error(std::string("pointnetvlad config: ") + key + " = " + v.dump() + " is not a number in [" +
                  nlohmann::json(lo).dump() + ", " + nlohmann::json(hi).dump() + "]");
    return v;
  };
  c.input.num_points = number("num_points", 1, 1 << 20).get<int>();
  c.input.max_range = number("max_range", 0x1p-10, 1e4).get<float>();
  c.input.min_range = number("min_range", 0, 1e4).get<float>();
  c.input.ground_cell = number("ground_cell", 0x1p-10, 1e4).get<float>();
  c.input.ground_clearance = number("ground_clearance", 0, 100).get<float>();
  if (!j.at("sample_seed").is_number_unsigned()) throw Error("pointnetvlad config: sample_seed is not a seed");
  c.input.seed = j.at("sample_seed").get<std::uint64_t>();
  const auto& w = j.at("mlp_widths");
  if (!w.is_array() || w.empty() || w.size() > 16) throw Error("pointnetvlad config: mlp_widths must list 1..16 widths");
  c.mlp_widths.clear();
  for (const auto& v : w) {
    if (!v.is_number_integer() || v.get<std::int64_t>() < 1 || v.get<std::int64_t>() > 4096)
      throw Error("pointnetvlad config: a width of mlp_widths is not in [1, 4096]");
    c.mlp_widths.push_back(v.get<int>());
  }
  c.netvlad_clusters = number("netvlad_clusters", 1, 1024).get<int>();
  c.output_dim = number("output_dim", 1, 65536).get<int>();
  c.validate();
  return c;
}

}  // namespace

void PointNetVladConfig::validate() const {
  input.validate();
  if (mlp_widths.empty() || mlp_widths.size() > 16) throw Error("pointnetvlad config: mlp_widths must list 1..16 widths");
  for (int w : mlp_widths)
    if (w < 1 || w > 4096) throw Error("pointnetvlad config: a width of mlp_widths is not in [1, 4096]");
  if (netvlad_clusters < 1 || netvlad_clusters > 1024) throw Error("pointnetvlad config: netvlad_clusters not in [1, 1024]");
  if (output_dim < 1 || output_dim > 65536) throw Error("pointnetvlad config: output_dim not in [1, 65536]");
  if (std::int64_t{netvlad_clusters} * point_feature_dim() * output_dim > kMaxWeights)
    throw Error("pointnetvlad config: the FC layer would hold more than 2^28 weights");
}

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

namespace {
PnvNet network_of(const PointNetVladConfig& config, const std::vector<NamedTensor>& tensors, const std::string& source) {
  PnvNet net(config);
  load_module_tensors(*net, tensors, source);
  return net;
}
}  // namespace

std::string serialize_pointnetvlad(PnvNetImpl& net) {
  return encode_tensor_file(kFormat, to_json(net.config()), module_tensors(net));
}

void save_pointnetvlad(const std::filesystem::path& path, PnvNetImpl& net) {
  write_file_atomic(path, serialize_pointnetvlad(net));
}

}  // namespace model

struct PointNetVladMethod::Impl {
  PointNetVladConfig config;
  model::PnvNet net{nullptr};
};

namespace model {
PointNetVladMethod make_pointnetvlad_method(PnvNetImpl& net) {
  auto impl = std::make_shared<PointNetVladMethod::Impl>();
  impl->config = net.config();
  impl->net = network_of(net.config(), module_tensors(net), "");
  impl->net->eval();
  return PointNetVladMethod(std::move(impl));
}
}  // namespace model

PointNetVladMethod::PointNetVladMethod(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

PointNetVladMethod PointNetVladMethod::random_init(std::uint64_t seed, const PointNetVladConfig& config) {
  model::PnvNet net(config);
  net->reset_parameters(seed);
  return model::make_pointnetvlad_method(*net);
}

PointNetVladMethod PointNetVladMethod::load(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::string bytes = read_file(path);
  PointNetVladConfig config;
  const auto tensors =
      model::decode_tensor_file(bytes, source, kFormat, [&](const nlohmann::json& j) { config = from_json(j); });
  auto impl = std::make_shared<Impl>();
  impl->config = config;
  impl->net = model::network_of(config, tensors, source);
  impl->net->eval();
  return PointNetVladMethod(std::move(impl));
}

void PointNetVladMethod::save(const std::filesystem::path& path) const {
  write_file_atomic(path, model::serialize_pointnetvlad(*impl_->net.ptr()));
}

std::filesystem::path PointNetVladMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_POINTNETVLAD_MODEL"); env && *env) return env;
  return model_path("pointnetvlad.dscm");
}

const PointNetVladConfig& PointNetVladMethod::config() const { return impl_->config; }
std::int64_t PointNetVladMethod::num_parameters() const { return impl_->net->num_parameters(); }

std::vector<std::vector<float>> PointNetVladMethod::describe_inputs(const std::vector<const float*>& inputs) const {
  if (inputs.empty()) return {};
  const std::int64_t B = static_cast<std::int64_t>(inputs.size()), N = impl_->config.input.num_points;
  torch::NoGradGuard no_grad;
  auto x = torch::empty({B, N, 3}, torch::kFloat32);
  float* px = x.data_ptr<float>();
  for (std::int64_t b = 0; b < B; ++b) std::copy(inputs[static_cast<std::size_t>(b)], inputs[static_cast<std::size_t>(b)] + 3 * N, px + b * 3 * N);
  // The module is only read (no grad, eval mode): concurrent forwards are safe.
  const auto d = impl_->net.ptr()->forward(x).contiguous();
  const float* pd = d.data_ptr<float>();
  const auto D = d.size(1);
  std::vector<std::vector<float>> out(inputs.size());
  for (std::int64_t b = 0; b < B; ++b) out[static_cast<std::size_t>(b)].assign(pd + b * D, pd + (b + 1) * D);
  return out;
}

std::vector<float> PointNetVladMethod::describe_input(const std::vector<float>& input) const {
  if (input.size() != 3 * static_cast<std::size_t>(impl_->config.input.num_points))
    throw Error("pointnetvlad: the input must hold num_points x 3 floats");
  return describe_inputs({input.data()}).front();
}

Descriptor PointNetVladMethod::describe(const PointCloud& cloud) const {
  Descriptor d;
  d.values = describe_input(pointnetvlad_input(cloud, impl_->config.input));
  d.rows = 1;
  d.cols = static_cast<std::uint32_t>(d.values.size());
  d.key = d.values;
  return d;
}

double PointNetVladMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  if (a.values.size() != b.values.size()) throw Error("pointnetvlad: descriptors of different sizes");
  return -l2_distance(a.values.data(), b.values.data(), a.values.size());
}

}  // namespace dsc
