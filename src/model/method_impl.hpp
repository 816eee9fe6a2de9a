#pragma once
// DscMethod's hidden state (internal to src/model): the configuration, a copy of the weights in
// file order (for save) and the fast inference plan built from them.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dsc/dsc_method.hpp"
#include "fast_net.hpp"

namespace dsc::model {

struct NamedTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;
};

// What a model file holds.
struct ModelBlob {
  NetworkConfig config;
  std::vector<NamedTensor> tensors;  // named_parameters() order
};

std::string encode_model(const ModelBlob& blob);
// Throws dsc::Error "<source_name>: ..." on anything malformed (not shape checks: the caller
// compares against the network the config implies).
ModelBlob decode_model(const std::string& bytes, const std::string& source_name);

}  // namespace dsc::model

namespace dsc {

struct DscMethod::Impl {
  model::ModelBlob blob;
  std::unique_ptr<model::FastNet> fast;
};

}  // namespace dsc
