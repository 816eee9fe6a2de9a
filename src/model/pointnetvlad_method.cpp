// PointNetVLAD: its model file and the Method, on the torch-free fast path (FastPnv). The LibTorch
// network and random_init (full builds) are in pointnetvlad.cpp.
#include <algorithm>
#include <cstdlib>
#include <memory>
#include <utility>

#include "dsc/atomic_file.hpp"
#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/resources.hpp"
#include "fast_pnv.hpp"
#include "tensor_file.hpp"

namespace dsc {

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

std::vector<std::pair<std::string, std::vector<std::int64_t>>> pointnetvlad_tensor_shapes(const PointNetVladConfig& c) {
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> s;
  std::int64_t in = 3;
  for (std::size_t l = 0; l < c.mlp_widths.size(); ++l) {
    const std::int64_t out = c.mlp_widths[l];
    s.push_back({"mlp" + std::to_string(l) + ".weight", {out, in}});
    s.push_back({"mlp" + std::to_string(l) + ".bias", {out}});
    in = out;
  }
  const std::int64_t K = c.netvlad_clusters;
  s.push_back({"netvlad.centroids", {K, in}});
  s.push_back({"netvlad.assign.weight", {K, in}});
  s.push_back({"netvlad.assign.bias", {K}});
  s.push_back({"fc.weight", {c.output_dim, K * in}});
  s.push_back({"fc.bias", {c.output_dim}});
  return s;
}

namespace {

// The error of `what` about a model, naming `source` when there is one.
Error model_error(const std::string& source, const std::string& what) {
  return source.empty() ? Error("pointnetvlad model: " + what) : file_error(source, what);
}

}  // namespace

std::string encode_pointnetvlad(const PointNetVladConfig& config, const std::vector<NamedTensor>& tensors) {
  return encode_tensor_file(kFormat, to_json(config), tensors);
}

}  // namespace model

struct PointNetVladMethod::Impl {
  PointNetVladConfig config;
  std::vector<model::NamedTensor> tensors;  // file order
  std::unique_ptr<model::FastPnv> fast;
};

namespace model {

PointNetVladMethod pointnetvlad_from_tensors(const PointNetVladConfig& config, std::vector<NamedTensor> tensors,
                                             const std::string& source) {
  const auto shapes = pointnetvlad_tensor_shapes(config);
  if (tensors.size() != shapes.size())
    throw model_error(source, "model has " + std::to_string(tensors.size()) + " tensors, its configuration implies " +
                                  std::to_string(shapes.size()));
  NamedWeights w;
  for (const auto& t : tensors) {
    const auto it = std::find_if(shapes.begin(), shapes.end(), [&](const auto& s) { return s.first == t.name; });
    if (it == shapes.end()) throw model_error(source, "unexpected tensor '" + t.name + "'");
    if (it->second != t.shape) throw model_error(source, "tensor '" + t.name + "' has the wrong shape");
    if (!w.emplace(t.name, t.data).second) throw model_error(source, "tensor '" + t.name + "' appears twice");
  }
  auto impl = std::make_shared<PointNetVladMethod::Impl>();
  impl->config = config;
  impl->tensors = std::move(tensors);
  impl->fast = std::make_unique<FastPnv>(config, w);
  return PointNetVladMethod(std::move(impl));
}

const std::vector<NamedTensor>& pointnetvlad_tensors(const PointNetVladMethod& method) { return method.impl()->tensors; }

}  // namespace model

PointNetVladMethod::PointNetVladMethod(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {
  if (!impl_ || !impl_->fast) throw Error("PointNetVladMethod: empty implementation", Error::Kind::Internal);
}

#ifndef DSC_HAVE_TORCH
// Without LibTorch: no initialiser (its random weights are the torch network's parameter order
// and generator); model files go straight to the fast path.
PointNetVladMethod PointNetVladMethod::random_init(std::uint64_t, const PointNetVladConfig&) {
  throw Error("PointNetVladMethod::random_init needs the LibTorch network: this dsc was built with "
              "DSC_BUILD_TRAINING=OFF");
}
#endif

PointNetVladMethod PointNetVladMethod::load(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::string bytes = read_file(path);
  PointNetVladConfig config;
  auto tensors =
      model::decode_tensor_file(bytes, source, kFormat, [&](const nlohmann::json& j) { config = from_json(j); });
  return model::pointnetvlad_from_tensors(config, std::move(tensors), source);
}

void PointNetVladMethod::save(const std::filesystem::path& path) const {
  write_file_atomic(path, model::encode_pointnetvlad(impl_->config, impl_->tensors));
}

std::filesystem::path PointNetVladMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_POINTNETVLAD_MODEL"); env && *env) return env;
  return model_path("pointnetvlad.dscm");
}

const PointNetVladConfig& PointNetVladMethod::config() const { return impl_->config; }

std::int64_t PointNetVladMethod::num_parameters() const {
  std::int64_t n = 0;
  for (const auto& t : impl_->tensors) n += static_cast<std::int64_t>(t.data.size());
  return n;
}

std::vector<std::vector<float>> PointNetVladMethod::describe_inputs(const std::vector<const float*>& inputs) const {
  std::vector<std::vector<float>> out;
  out.reserve(inputs.size());
  for (const float* x : inputs) out.push_back(impl_->fast->forward(x));
  return out;
}

std::vector<float> PointNetVladMethod::describe_input(const std::vector<float>& input) const {
  if (input.size() != 3 * static_cast<std::size_t>(impl_->config.input.num_points))
    throw Error("pointnetvlad: the input must hold num_points x 3 floats");
  return impl_->fast->forward(input.data());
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
