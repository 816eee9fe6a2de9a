#pragma once
// The fast inference path of the PointNetVLAD network: no torch, one OpenBLAS sgemm per MLP layer
// over the N x C point matrix (bias and ReLU in place), FastNetVlad (DSC's NetVLAD code), the FC
// as one sgemv and L2 normalisation. Computes the same function as PnvNetImpl::forward
// (tests/model/test_pointnetvlad.cpp checks it to 1e-5 per value). Immutable after construction,
// so forward() may be called from several threads at once. What PointNetVladMethod describes
// with, in every build; the LibTorch network (pointnetvlad_net.hpp) is for training.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dsc/pointnetvlad.hpp"
#include "fast_netvlad.hpp"
#include "method_impl.hpp"

namespace dsc::model {

class FastPnv {
 public:
  // Weights by the names of PnvNetImpl::named_parameters(); dsc::Error if one is missing or of
  // the wrong size for `config`.
  FastPnv(const PointNetVladConfig& config, const NamedWeights& weights);

  // points: config().input.num_points x 3 floats, row-major (pointnetvlad_input) -> output_dim
  // floats, unit L2 norm.
  std::vector<float> forward(const float* points) const;

  const PointNetVladConfig& config() const { return config_; }

 private:
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> wt;  // [in, out] (transposed Linear weight)
    std::vector<float> bias;
  };
  PointNetVladConfig config_;
  std::vector<Layer> mlp_;
  FastNetVlad netvlad_;
  std::vector<float> fc_w_;  // [output_dim, K * D]
  std::vector<float> fc_b_;  // [output_dim]
};

// name -> shape of every tensor `config` implies, in PnvNetImpl::named_parameters() order.
std::vector<std::pair<std::string, std::vector<std::int64_t>>> pointnetvlad_tensor_shapes(const PointNetVladConfig& config);

// The PointNetVLAD model file's bytes (magic "DSCPNVLD", the container of docs/model.md).
std::string encode_pointnetvlad(const PointNetVladConfig& config, const std::vector<NamedTensor>& tensors);
// The method describing with `tensors` (named_parameters() order) on the fast path. Throws
// dsc::Error "<source>: ..." when a tensor is missing, repeated, unexpected or of the wrong shape
// for `config` (without a source: the bare message).
PointNetVladMethod pointnetvlad_from_tensors(const PointNetVladConfig& config, std::vector<NamedTensor> tensors,
                                             const std::string& source);
// The method's weights, in file order.
const std::vector<NamedTensor>& pointnetvlad_tensors(const PointNetVladMethod& method);

}  // namespace dsc::model
