#pragma once
// A LibTorch module's parameters as a model file's tensors and back (internal, torch builds).
#include <string>
#include <vector>

#include <torch/torch.h>

#include "method_impl.hpp"

namespace dsc::model {

// named_parameters() in order, float32 copies.
std::vector<NamedTensor> module_tensors(torch::nn::Module& module);
// Copies `tensors` into the module's parameters; dsc::Error naming `source` when their count,
// names or shapes differ from the module's.
void load_module_tensors(torch::nn::Module& module, const std::vector<NamedTensor>& tensors, const std::string& source);

}  // namespace dsc::model
