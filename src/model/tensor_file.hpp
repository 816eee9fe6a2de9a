#pragma once
// The container of every model file (internal to src/model): magic, format version, a JSON header
// {"config": ..., "tensors": [{"name", "shape"}, ...]}, the float32 weights and an FNV-1a
// checksum (layout: model_file.cpp). DSC's files carry magic "DSCMODEL", PointNetVLAD's
// "DSCPNVLD".
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"

#include "method_impl.hpp"

namespace dsc::model {

struct TensorFileFormat {
  char magic[8];
  std::uint32_t version;
  const char* what;  // "dsc model file": named in the bad-magic error
};

std::string encode_tensor_file(const TensorFileFormat& format, const nlohmann::json& config,
                               const std::vector<NamedTensor>& tensors);
// Throws dsc::Error "<source>: ..." on anything malformed; read_config gets the "config" object
// before any tensor is read (its dsc::Error is rethrown naming the source).
std::vector<NamedTensor> decode_tensor_file(const std::string& bytes, const std::string& source,
                                            const TensorFileFormat& format,
                                            const std::function<void(const nlohmann::json&)>& read_config);

// A model M(config, tensors) of tensors T {name, shape, data} from `path`, its configuration
// read by from_json: every error names the file.
template <class M, class T, class FromJson>
M load_tensor_model(const std::filesystem::path& path, const TensorFileFormat& format, FromJson from_json) {
  const std::string source = path.string();
  const std::string bytes = read_file(path);
  decltype(from_json(nlohmann::json())) config;
  auto named = decode_tensor_file(bytes, source, format, [&](const nlohmann::json& j) { config = from_json(j); });
  std::vector<T> t;
  for (auto& n : named) t.push_back({n.name, n.shape, std::move(n.data)});
  try {
    return M(config, std::move(t));
  } catch (const Error& e) {
    throw file_error(source, e.what());
  }
}

// Writes tensors T {name, shape, data} with their configuration's JSON to `path` (atomically).
template <class T>
void save_tensor_model(const std::filesystem::path& path, const TensorFileFormat& format, const nlohmann::json& config,
                       const std::vector<T>& tensors) {
  std::vector<NamedTensor> named;
  for (const auto& t : tensors) named.push_back({t.name, t.shape, t.data});
  write_file_atomic(path, encode_tensor_file(format, config, named));
}

// Checks tensors T {name, shape, data} against the expected (name, shape) list, in order, and
// that every value is finite; throws dsc::Error "<what>: ...".
template <class T>
void check_tensors(const std::string& what, const std::vector<std::pair<std::string, std::vector<std::int64_t>>>& shapes,
                   const std::vector<T>& tensors) {
  if (tensors.size() != shapes.size())
    throw Error(what + ": " + std::to_string(tensors.size()) + " tensors, the configuration implies " +
                std::to_string(shapes.size()));
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    std::int64_t n = 1;
    for (auto d : shapes[i].second) n *= d;
    if (tensors[i].name != shapes[i].first || tensors[i].shape != shapes[i].second ||
        static_cast<std::int64_t>(tensors[i].data.size()) != n)
      throw Error(what + ": tensor " + std::to_string(i) + " ('" + tensors[i].name + "') is not " + shapes[i].first +
                  " of the configuration's shape");
    for (float v : tensors[i].data)
      if (!std::isfinite(v)) throw Error(what + ": tensor '" + tensors[i].name + "' holds a non-finite value");
  }
}

}  // namespace dsc::model
