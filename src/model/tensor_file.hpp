#pragma once
// The container of every model file (internal to src/model): magic, format version, a JSON header
// {"config": ..., "tensors": [{"name", "shape"}, ...]}, the float32 weights and an FNV-1a
// checksum (layout: model_file.cpp). DSC's files carry magic "DSCMODEL", PointNetVLAD's
// "DSCPNVLD".
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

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

}  // namespace dsc::model
