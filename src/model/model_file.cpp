// The model file: weights + NetworkConfig + format version in one file.
//
//   offset  size  content
//   0       8     magic "DSCMODEL"
//   8       4     uint32 format version (NetworkConfig::kFormatVersion)
//   12      8     uint64 J: length of the JSON header
//   20      J     JSON {"config": {...}, "tensors": [{"name": ..., "shape": [...]}, ...]}
//   20+J    8     uint64 F: number of float32 values
//   28+J    4F    the tensors' values, row-major, in "tensors" order
//   28+J+4F 8     uint64 FNV-1a 64 of every byte before it
// All integers and floats little-endian (the host order of every supported platform).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "dsc/byte_order.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "fast_method.hpp"
#include "method_impl.hpp"
#include "tensor_file.hpp"
#ifdef DSC_HAVE_TORCH
#include "module_tensors.hpp"
#include "network.hpp"
#endif

namespace dsc::model {

namespace {

std::uint64_t checksum_of(std::string_view bytes) { return fnv1a(bytes, kFnv1aBasisFileV1); }

template <class T>
T get(const std::string& in, std::size_t& pos, const std::string& source) {
  if (in.size() - pos < sizeof(T)) throw file_error(source, "model file truncated");
  T v;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

nlohmann::json to_json(const NetworkConfig& c) {
  const auto& s = c.features.segmentation;
  nlohmann::json j = {{"num_sectors", s.num_sectors},
          {"num_rings", s.num_rings},
          {"max_range", s.max_range},
          {"min_points", c.features.min_points},
          {"k_euclidean", c.k_euclidean},
          {"k_eigen", c.k_eigen},
          {"euclidean_widths", c.euclidean_widths},
          {"eigen_widths", c.eigen_widths},
          {"leaky_relu_slope", c.leaky_relu_slope},
          {"netvlad_clusters", c.netvlad_clusters},
          {"output_dim", c.output_dim},
          {"eigen_transform", to_string(c.eigen_transform)},
          {"euclidean_frame", to_string(c.euclidean_frame)},
          {"eigen_log_epsilon", c.eigen_log_epsilon}};
  // Only when on, so that a file of the paper's network keeps its bytes.
  if (c.has_layout()) {
    j["layout_sectors"] = c.layout_sectors;
    j["layout_rings"] = c.layout_rings;
    j["layout_width"] = c.layout_width;
    if (c.layout_readout != LayoutReadout::Grid) j["layout_readout"] = to_string(c.layout_readout);
  }
  if (c.has_max_height()) j["max_height_unit"] = c.max_height_unit;
  if (c.max_height_elevation_deg > 0.f) j["max_height_elevation_deg"] = c.max_height_elevation_deg;
  if (c.canonical_heading) j["canonical_heading"] = true;
  if (c.signature_weight > 0.f) j["signature_weight"] = c.signature_weight;
  if (std::isfinite(c.loop_threshold)) j["loop_threshold"] = c.loop_threshold;
  return j;
}

// Bounds of the configuration a model file may hold (docs/model.md, model file): far beyond any
// trained network, small enough that a network of them fits in memory. A config is checked
// against them before anything is converted or allocated, so a crafted file gets an error naming
// the field instead of an integer overflow or a bad_alloc. (Bounds are exact floats: a value
// that passes keeps passing after the float round trip of a save.)
struct Bound {
  const char* key;
  double lo, hi;
};
constexpr Bound kBounds[] = {
    {"num_sectors", 1, 1024},   {"num_rings", 1, 1024},       {"max_range", 0x1p-10, 1e4},
    {"min_points", 3, 1 << 20}, {"k_euclidean", 1, 256},     {"k_eigen", 1, 256},
    {"netvlad_clusters", 1, 1024}, {"output_dim", 1, 65536}, {"leaky_relu_slope", 0, 1},
    {"eigen_log_epsilon", 0x1p-100, 1e6}, {"layout_sectors", 0, 360}, {"layout_rings", 0, 360},
    {"layout_width", 0, 4096}, {"max_height_unit", 0, 1e4}, {"signature_weight", 0, NetworkConfig::kMaxSignatureWeight},
    {"loop_threshold", 0x1p-20, NetworkConfig::kMaxLoopThreshold}};
constexpr Bound kWidthBound = {"widths", 1, 4096};
constexpr std::size_t kMaxLayers = 16;
constexpr std::int64_t kMaxSegments = 1 << 18;  // num_sectors x num_rings
constexpr std::int64_t kMaxWeights = std::int64_t{1} << 28;  // of the FC, the largest layer

void check_number(const nlohmann::json& v, const Bound& b, const std::string& key) {
  if (!v.is_number()) throw Error("network config: " + key + " is not a number");
  const double x = v.get<double>();
  if (!(x >= b.lo && x <= b.hi)) {
    throw Error("network config: " + key + " = " + v.dump() + " is outside [" + nlohmann::json(b.lo).dump() + ", " +
                nlohmann::json(b.hi).dump() + "]");
  }
}

void check_bounds(const nlohmann::json& j) {
  for (const Bound& b : kBounds)
    if (j.contains(b.key)) check_number(j[b.key], b, b.key);
  for (const char* key : {"euclidean_widths", "eigen_widths"}) {
    if (!j.contains(key)) continue;
    const auto& w = j[key];
    if (!w.is_array() || w.empty() || w.size() > kMaxLayers)
      throw Error(std::string("network config: ") + key + " must be a list of 1.." + std::to_string(kMaxLayers) + " widths");
    for (const auto& v : w) check_number(v, kWidthBound, key);
  }
}

// After conversion: the products the network allocates.
void check_sizes(const NetworkConfig& c) {
  const auto& s = c.features.segmentation;
  if (std::int64_t{s.num_sectors} * s.num_rings > kMaxSegments)
    throw Error("network config: num_sectors x num_rings exceeds " + std::to_string(kMaxSegments) + " segments");
  const std::int64_t cells = std::int64_t{c.layout_sectors} * c.layout_rings;
  const std::int64_t fc_in = std::int64_t{c.netvlad_clusters} * c.node_feature_dim() + cells * c.layout_width;
  if (fc_in * c.output_dim > kMaxWeights)
    throw Error("network config: the final layer would hold " + std::to_string(fc_in * c.output_dim) +
                " weights (the limit is 2^28)");
}

NetworkConfig from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("network config: not a JSON object");
  check_bounds(j);
  NetworkConfig c;
  auto& s = c.features.segmentation;
  s.num_sectors = j.value("num_sectors", s.num_sectors);
  s.num_rings = j.value("num_rings", s.num_rings);
  s.max_range = j.value("max_range", s.max_range);
  c.features.min_points = j.value("min_points", c.features.min_points);
  c.k_euclidean = j.value("k_euclidean", c.k_euclidean);
  c.k_eigen = j.value("k_eigen", c.k_eigen);
  c.euclidean_widths = j.value("euclidean_widths", c.euclidean_widths);
  c.eigen_widths = j.value("eigen_widths", c.eigen_widths);
  c.leaky_relu_slope = j.value("leaky_relu_slope", c.leaky_relu_slope);
  c.netvlad_clusters = j.value("netvlad_clusters", c.netvlad_clusters);
  c.output_dim = j.value("output_dim", c.output_dim);
  c.eigen_transform = eigen_transform_from_string(j.value("eigen_transform", std::string(to_string(c.eigen_transform))));
  c.eigen_log_epsilon = j.value("eigen_log_epsilon", c.eigen_log_epsilon);
  // Absent in files written before the option existed: those are the paper's sensor frame.
  c.euclidean_frame = edge_frame_from_string(j.value("euclidean_frame", std::string("sensor")));
  // Absent: no layout pooling (the paper's network).
  c.layout_sectors = j.value("layout_sectors", 0);
  c.layout_rings = j.value("layout_rings", 0);
  c.layout_width = j.value("layout_width", c.layout_width);
  // Absent: the sensor-anchored grid.
  c.layout_readout = layout_readout_from_string(j.value("layout_readout", std::string("grid")));
  // Absent: no segment height input (the paper's network).
  c.max_height_unit = j.value("max_height_unit", 0.f);
  c.max_height_elevation_deg = j.value("max_height_elevation_deg", 0.f);
  c.canonical_heading = j.value("canonical_heading", false);
  c.signature_weight = j.value("signature_weight", 0.f);
  // Absent: no verification gate.
  c.loop_threshold = j.value("loop_threshold", std::numeric_limits<float>::infinity());
  c.validate();
  check_sizes(c);
  return c;
}

}  // namespace

std::string config_to_json(const NetworkConfig& config) { return to_json(config).dump(); }

NetworkConfig config_from_json(const std::string& text) {
  try {
    return from_json(nlohmann::json::parse(text));
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("network config: ") + e.what());
  }
}

std::string encode_tensor_file(const TensorFileFormat& format, const nlohmann::json& config,
                               const std::vector<NamedTensor>& tensor_list) {
  nlohmann::json tensors = nlohmann::json::array();
  std::uint64_t floats = 0;
  for (const auto& t : tensor_list) {
    tensors.push_back({{"name", t.name}, {"shape", t.shape}});
    floats += t.data.size();
  }
  const std::string header = nlohmann::json{{"config", config}, {"tensors", tensors}}.dump();
  std::string out(format.magic, sizeof(format.magic));
  dsc::append_bytes<std::uint32_t>(out, format.version);
  dsc::append_bytes<std::uint64_t>(out, header.size());
  out += header;
  dsc::append_bytes<std::uint64_t>(out, floats);
  for (const auto& t : tensor_list)
    out.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * sizeof(float));
  dsc::append_bytes<std::uint64_t>(out, checksum_of(out));
  return out;
}

std::string encode_model(const ModelBlob& blob) {
  return encode_tensor_file({{'D', 'S', 'C', 'M', 'O', 'D', 'E', 'L'}, NetworkConfig::kFormatVersion, "dsc model file"},
                            to_json(blob.config), blob.tensors);
}

std::vector<NamedTensor> decode_tensor_file(const std::string& in, const std::string& source,
                                            const TensorFileFormat& format,
                                            const std::function<void(const nlohmann::json&)>& read_config) {
  if (in.size() < sizeof(format.magic) || std::memcmp(in.data(), format.magic, sizeof(format.magic)) != 0)
    throw file_error(source, std::string("not a ") + format.what + " (bad magic)");
  std::size_t pos = sizeof(format.magic);
  const auto version = get<std::uint32_t>(in, pos, source);
  if (version != format.version)
    throw file_error(source, "model format version " + std::to_string(version) + ", this build reads version " +
                                 std::to_string(format.version));
  const auto header_len = get<std::uint64_t>(in, pos, source);
  if (header_len > in.size() - pos) throw file_error(source, "model file truncated (header)");
  const std::string header = in.substr(pos, header_len);
  pos += header_len;
  const auto floats = get<std::uint64_t>(in, pos, source);
  if (floats > (in.size() - pos) / sizeof(float)) throw file_error(source, "model file truncated (weights)");
  const std::size_t data_pos = pos;
  pos += floats * sizeof(float);
  const std::size_t checked = pos;
  const auto checksum = get<std::uint64_t>(in, pos, source);
  if (pos != in.size()) throw file_error(source, "model file has trailing bytes");
  if (checksum != checksum_of(std::string_view(in).substr(0, checked))) throw file_error(source, "model file corrupt (checksum mismatch)");

  std::vector<NamedTensor> out;
  try {
    const auto j = nlohmann::json::parse(header);
    read_config(j.at("config"));
    std::size_t offset = 0;
    for (const auto& t : j.at("tensors")) {
      NamedTensor nt;
      nt.name = t.at("name").get<std::string>();
      nt.shape = t.at("shape").get<std::vector<std::int64_t>>();
      std::uint64_t count = 1;
      for (auto d : nt.shape) {
        if (d < 0) throw file_error(source, "tensor '" + nt.name + "' has a negative dimension");
        // count * d <= the stored weights, without overflow: a larger shape is refused here.
        if (d != 0 && count > (floats - offset) / static_cast<std::uint64_t>(d))
          throw file_error(source, "tensor shapes exceed the stored weights");
        count *= static_cast<std::uint64_t>(d);
      }
      if (count > floats - offset) throw file_error(source, "tensor shapes exceed the stored weights");
      nt.data.resize(count);
      if (count > 0)
        std::memcpy(nt.data.data(), in.data() + data_pos + offset * sizeof(float), count * sizeof(float));
      // What a diverged training saves: a valid checksum over NaN weights. Refused here, not
      // described as NaN descriptors.
      for (std::uint64_t k = 0; k < count; ++k) {
        if (!std::isfinite(nt.data[k])) {
          throw file_error(source, "tensor '" + nt.name + "' holds a non-finite weight (value " + std::to_string(k) +
                                       "): the model is broken (a diverged training?)");
        }
      }
      offset += count;
      out.push_back(std::move(nt));
    }
    if (offset != floats) throw file_error(source, "stored weights exceed the tensor shapes");
  } catch (const nlohmann::json::exception& e) {
    throw file_error(source, std::string("model header malformed: ") + e.what());
  } catch (const Error& e) {
    if (std::string(e.what()).rfind(source, 0) == 0) throw;
    throw file_error(source, e.what());
  }
  return out;
}

ModelBlob decode_model(const std::string& in, const std::string& source) {
  ModelBlob blob;
  blob.tensors = decode_tensor_file(in, source, {{'D', 'S', 'C', 'M', 'O', 'D', 'E', 'L'}, NetworkConfig::kFormatVersion,
                                                 "dsc model file"},
                                    [&](const nlohmann::json& config) { blob.config = from_json(config); });
  return blob;
}

DscMethod method_from_blob(ModelBlob blob, const std::string& source) {
  auto impl = std::make_shared<DscMethod::Impl>();
  impl->blob = std::move(blob);
  NamedWeights w;
  for (const auto& t : impl->blob.tensors) {
    if (!w.emplace(t.name, t.data).second) throw file_error(source, "tensor '" + t.name + "' appears twice");
  }
  try {
    impl->fast = std::make_unique<FastNet>(impl->blob.config, w);
  } catch (const Error& e) {
    if (source.empty()) throw;
    throw file_error(source, e.what());
  }
  return DscMethod(std::move(impl));
}

#ifdef DSC_HAVE_TORCH
std::vector<NamedTensor> module_tensors(torch::nn::Module& module) {
  std::vector<NamedTensor> out;
  torch::NoGradGuard no_grad;
  for (const auto& item : module.named_parameters(true)) {
    NamedTensor t;
    t.name = item.key();
    auto v = item.value().detach().to(torch::kCPU, torch::kFloat32).contiguous();
    t.shape = v.sizes().vec();
    t.data.assign(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
    out.push_back(std::move(t));
  }
  return out;
}

void load_module_tensors(torch::nn::Module& module, const std::vector<NamedTensor>& tensors, const std::string& source) {
  torch::NoGradGuard no_grad;
  auto params = module.named_parameters(true);
  if (params.size() != tensors.size())
    throw file_error(source, "model has " + std::to_string(tensors.size()) + " tensors, its configuration implies " +
                                 std::to_string(params.size()));
  for (const auto& t : tensors) {
    const torch::Tensor* p = params.find(t.name);
    if (!p) throw file_error(source, "unexpected tensor '" + t.name + "'");
    if (p->sizes().vec() != t.shape) throw file_error(source, "tensor '" + t.name + "' has the wrong shape");
    p->copy_(torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32));
  }
}

namespace {

ModelBlob blob_of(DscNetImpl& net) {
  ModelBlob blob;
  blob.config = net.config();
  blob.tensors = module_tensors(net);
  return blob;
}

DscNet network_of(const ModelBlob& blob, const std::string& source) {
  DscNet net(blob.config);
  load_module_tensors(*net, blob.tensors, source);
  return net;
}

}  // namespace

std::string serialize_network(DscNetImpl& net) { return encode_model(blob_of(net)); }

DscNet deserialize_network(const std::string& bytes, const std::string& source_name) {
  return network_of(decode_model(bytes, source_name), source_name);
}

void save_network(const std::filesystem::path& path, DscNetImpl& net) {
  write_file_atomic(path, serialize_network(net));
}

DscNet load_network(const std::filesystem::path& path) { return deserialize_network(read_file(path), path.string()); }

DscMethod make_method(DscNetImpl& net) { return method_from_blob(blob_of(net), ""); }
#endif  // DSC_HAVE_TORCH

}  // namespace dsc::model
