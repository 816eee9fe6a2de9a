#pragma once
// The PointNetVLAD network in LibTorch (internal header: src/model and src/train only).
//
//   PnvNet net(config);  net->reset_parameters(seed);
//   torch::Tensor d = net->forward(points);     // points [B, N, 3] -> [B, output_dim], unit rows
//   dsc::PointNetVladMethod m = make_pointnetvlad_method(*net);   // a snapshot of the weights
//   PnvNet ref = pointnetvlad_network(m);      // back: the torch network of a method's weights
//
// Shared per-point MLP (Linear + ReLU per layer: PointNet's 1x1 convolutions, without its
// BatchNorm and input T-net), NetVLAD (the DSC network's module, every point valid), FC, L2
// normalisation. Parameters in named_parameters() order: mlp0.., netvlad, fc = the file order.
#include <filesystem>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "dsc/pointnetvlad.hpp"
#include "network.hpp"

namespace dsc::model {

class PnvNetImpl : public torch::nn::Module {
 public:
  explicit PnvNetImpl(const PointNetVladConfig& config);
  torch::Tensor forward(const torch::Tensor& points);
  // reset_module_parameters, then the MLP weights scaled by sqrt(6) (He-uniform bounds,
  // sqrt(6 / fan_in)) and its biases 0: without PointNet's BatchNorm the ReLU layers would
  // otherwise shrink the features layer by layer, and biases of U(-1/sqrt(3), 1/sqrt(3)) would
  // swamp the first layer's input (coordinates / 60 m, mostly below 0.3), until every scan gets
  // nearly the same descriptor.
  void reset_parameters(std::uint64_t seed);
  const PointNetVladConfig& config() const { return config_; }
  std::int64_t num_parameters() const;

  std::vector<torch::nn::Linear> mlp;
  NetVlad netvlad{nullptr};
  torch::nn::Linear fc{nullptr};

 private:
  PointNetVladConfig config_;
};
TORCH_MODULE(PnvNet);

// Model file bytes (magic "DSCPNVLD"; the container of docs/model.md) and back.
std::string serialize_pointnetvlad(PnvNetImpl& net);
// Atomic.
void save_pointnetvlad(const std::filesystem::path& path, PnvNetImpl& net);
// A method describing with a copy of the network's current weights (on the fast path, FastPnv).
PointNetVladMethod make_pointnetvlad_method(PnvNetImpl& net);
// A network (eval mode) holding a copy of the method's weights: the reference the fast path is
// tested against.
PnvNet pointnetvlad_network(const PointNetVladMethod& method);
// The torch forward of prepared inputs (num_points x 3 floats each) in one batch, without grad;
// rows in order. The module is only read: concurrent calls are safe.
std::vector<std::vector<float>> torch_describe_inputs(PnvNetImpl& net, const std::vector<const float*>& inputs);

}  // namespace dsc::model
