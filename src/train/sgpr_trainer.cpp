// SGPR's graph similarity network in LibTorch: the layers of SgprMethod's plain forward with
// their batch norms (folded into the weights on export), trained with binary cross-entropy on
// pairs labelled by the distance of their frames (dsc/sgpr_train.hpp).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dsc/error.hpp"
#include "dsc/sgpr_train.hpp"
#include "dsc/splitmix64.hpp"
#include "rounds.hpp"

namespace dsc::sgpr {

namespace {

namespace F = torch::nn::functional;

// The EdgeConv / 1x1 layers: (name, input width).
std::vector<std::pair<std::string, int>> conv_layers(const SgprConfig& c) {
  return {{"geo1", 6},
          {"geo2", 2 * c.filters1},
          {"geo3", 2 * c.filters2},
          {"sem1", 2 * kNodeClasses},
          {"sem2", 2 * c.filters1},
          {"sem3", 2 * c.filters2},
          {"end", 2 * c.filters3}};
}

struct SgprNetImpl : torch::nn::Module {
  // folded: each layer a biased linear map (the exported weights); else bias-free with a batch
  // norm after it (training).
  SgprNetImpl(const SgprConfig& c, bool is_folded) : config(c), folded(is_folded) {
    const int outs[] = {c.filters1, c.filters2, c.filters3, c.filters1, c.filters2, c.filters3, c.filters3};
    int i = 0;
    for (const auto& [name, in] : conv_layers(c)) {
      lin.push_back(register_module(name, torch::nn::Linear(torch::nn::LinearOptions(in, outs[i]).bias(folded))));
      if (!folded) bn.push_back(register_module(name + "_bn", torch::nn::BatchNorm1d(outs[i])));
      ++i;
    }
    const int f = c.filters3, t = c.tensor_neurons;
    att = register_parameter("att", torch::zeros({f, f}));
    ntn_w = register_parameter("ntn_w", torch::zeros({f, f, t}));
    ntn_block = register_parameter("ntn_block", torch::zeros({t, 2 * f}));
    ntn_bias = register_parameter("ntn_bias", torch::zeros({t}));
    fc1 = register_module("fc1", torch::nn::Linear(t, c.bottleneck));
    score = register_module("score", torch::nn::Linear(c.bottleneck, 1));
  }

  torch::Tensor layer(std::size_t l, const torch::Tensor& x) {
    auto y = lin[l](x);
    if (!folded) {
      const auto shape = y.sizes().vec();
      y = bn[l](y.reshape({-1, shape.back()})).reshape(shape);
    }
    return F::leaky_relu(y, F::LeakyReLUFuncOptions().negative_slope(0.2));
  }

  // x: B x N x C -> B x N x out. The neighbours by sgpr::knn (the plain forward's, ties and all).
  torch::Tensor edge(std::size_t l, const torch::Tensor& x) {
    const auto B = x.size(0), N = x.size(1), C = x.size(2);
    const int k = config.k;
    auto idx = torch::empty({B, N, k}, torch::kLong);
    const auto xc = x.detach().contiguous();
    for (std::int64_t b = 0; b < B; ++b) {
      const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(
          xc.data_ptr<float>() + b * N * C, N, C);
      const auto nn = knn(Eigen::MatrixXf(m), k);
      auto* dst = idx.data_ptr<std::int64_t>() + b * N * k;
      for (std::size_t i = 0; i < nn.size(); ++i) dst[i] = nn[i] + b * N;
    }
    const auto flat = x.reshape({B * N, C});
    const auto nb = flat.index_select(0, idx.view(-1)).view({B, N, k, C});
    const auto centre = x.unsqueeze(2).expand({B, N, k, C});
    return std::get<0>(layer(l, torch::cat({nb - centre, centre}, 3)).max(2));
  }

  // x: B x N x 15 -> B x f3 graph embeddings.
  torch::Tensor embed(const torch::Tensor& x) {
    auto geo = x.slice(2, 0, 3), sem = x.slice(2, 3);
    for (std::size_t l = 0; l < 3; ++l) geo = edge(l, geo);
    for (std::size_t l = 3; l < 6; ++l) sem = edge(l, sem);
    const auto u = layer(6, torch::cat({geo, sem}, 2));                         // B x N x f
    const auto context = torch::tanh(torch::matmul(u, att).mean(1));            // B x f
    const auto a = torch::sigmoid(torch::bmm(u, context.unsqueeze(2)));         // B x N x 1
    return torch::bmm(u.transpose(1, 2), a).squeeze(2);                         // B x f
  }

  // e1, e2: B x f -> B logits (the score is their sigmoid; the loss reads the logits, which do
  // not saturate).
  torch::Tensor head(const torch::Tensor& e1, const torch::Tensor& e2) {
    const auto bil = torch::einsum("ba,act,bc->bt", {e1, ntn_w, e2});
    const auto block = torch::matmul(torch::cat({e1, e2}, 1), ntn_block.t());
    const auto s = torch::relu(bil + block + ntn_bias);
    return score(torch::relu(fc1(s))).squeeze(1);
  }

  SgprConfig config;
  bool folded;
  std::vector<torch::nn::Linear> lin;
  std::vector<torch::nn::BatchNorm1d> bn;
  torch::Tensor att, ntn_w, ntn_block, ntn_bias;
  torch::nn::Linear fc1{nullptr}, score{nullptr};
};
TORCH_MODULE(SgprNet);

torch::Tensor from(const SgprTensor& t) {
  return torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32).clone();
}

// Weights of `m` into `net` (folded: weights and biases; else weights only, batch norms fresh).
void load_weights(SgprNetImpl& net, const SgprMethod& m) {
  torch::NoGradGuard no_grad;
  const auto& t = m.tensors();
  for (std::size_t l = 0; l < net.lin.size(); ++l) {
    net.lin[l]->weight.copy_(from(t[2 * l]));
    if (net.folded) net.lin[l]->bias.copy_(from(t[2 * l + 1]));
  }
  net.att.copy_(from(t[14]));
  net.ntn_w.copy_(from(t[15]));
  net.ntn_block.copy_(from(t[16]));
  net.ntn_bias.copy_(from(t[17]));
  net.fc1->weight.copy_(from(t[18]));
  net.fc1->bias.copy_(from(t[19]));
  net.score->weight.copy_(from(t[20]));
  net.score->bias.copy_(from(t[21]));
}

std::vector<float> values(const torch::Tensor& t) {
  const auto c = t.detach().contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// The training network's weights with each batch norm (running statistics) folded in.
SgprMethod export_weights(SgprNetImpl& net) {
  const auto shapes = sgpr_tensor_shapes(net.config);
  std::vector<SgprTensor> out;
  for (std::size_t l = 0; l < net.lin.size(); ++l) {
    const auto& bn = net.bn[l];
    const auto scale = bn->weight.detach() / torch::sqrt(bn->running_var + bn->options.eps());
    const auto w = net.lin[l]->weight.detach() * scale.unsqueeze(1);
    const auto b = bn->bias.detach() - bn->running_mean * scale;
    out.push_back({shapes[2 * l].first, shapes[2 * l].second, values(w)});
    out.push_back({shapes[2 * l + 1].first, shapes[2 * l + 1].second, values(b)});
  }
  for (const auto& t : {net.att, net.ntn_w, net.ntn_block, net.ntn_bias, net.fc1->weight, net.fc1->bias,
                        net.score->weight, net.score->bias}) {
    const std::size_t i = out.size();
    out.push_back({shapes[i].first, shapes[i].second, values(t)});
  }
  return SgprMethod(net.config, std::move(out));
}

torch::Tensor batch_input(const std::vector<const std::vector<Node>*>& graphs, int max_nodes) {
  const auto B = static_cast<std::int64_t>(graphs.size());
  auto x = torch::empty({B, max_nodes, 3 + kNodeClasses});
  for (std::int64_t b = 0; b < B; ++b) {
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m = node_input(*graphs[b], max_nodes);
    std::copy(m.data(), m.data() + m.size(), x.data_ptr<float>() + b * m.size());
  }
  return x;
}

}  // namespace

void GraphSet::add(std::uint32_t drive_id, std::uint32_t frame_index, const Eigen::Vector3d& p,
                   std::vector<std::vector<Node>> versions) {
  if (versions.empty()) throw Error("sgpr training: a frame without a graph", Error::Kind::Internal);
  graphs.push_back(std::move(versions));
  position.push_back(p);
  drive.push_back(drive_id);
  index.push_back(frame_index);
}

double torch_pair_score(const SgprMethod& method, const std::vector<Node>& a, const std::vector<Node>& b) {
  torch::NoGradGuard no_grad;
  SgprNet net(method.config(), true);
  load_weights(*net, method);
  net->eval();
  const auto e = net->embed(batch_input({&a, &b}, method.config().graph.max_nodes));
  return torch::sigmoid(net->head(e.slice(0, 0, 1), e.slice(0, 1, 2))).item<double>();
}

SgprTrainResult train_sgpr(const SgprTrainConfig& config, const GraphSet& set,
                           const std::function<double(const SgprMethod&)>& validate,
                           const std::function<void(const SgprCheckpoint&)>& on_checkpoint) {
  config.network.validate();
  if (config.batch < 2 || !(config.lr > 0) || !(config.weight_decay >= 0) || config.steps_per_checkpoint < 1 ||
      !(config.positive_distance > 0) || !(config.negative_distance >= config.positive_distance))
    throw Error("sgpr training: batch >= 2, lr > 0, weight_decay >= 0, steps_per_checkpoint >= 1, "
                "0 < positive_distance <= negative_distance needed");
  // Positives of each frame (near and revisit), and the frames of each drive.
  const std::size_t n = set.size();
  std::vector<std::vector<std::uint32_t>> near(n), revisit(n);
  std::vector<std::vector<std::uint32_t>> of_drive;
  const double p2 = config.positive_distance * config.positive_distance;
  for (std::size_t i = 0; i < n; ++i) {
    if (set.drive[i] >= of_drive.size()) of_drive.resize(set.drive[i] + 1);
    of_drive[set.drive[i]].push_back(static_cast<std::uint32_t>(i));
  }
  for (const auto& frames : of_drive)
    for (const auto i : frames)
      for (const auto j : frames) {
        if (i == j || (set.position[i] - set.position[j]).squaredNorm() > p2) continue;
        const auto gap = std::abs(static_cast<long long>(set.index[i]) - static_cast<long long>(set.index[j]));
        (gap > config.revisit_gap ? revisit[i] : near[i]).push_back(j);
      }
  std::vector<std::uint32_t> anchors;
  for (std::size_t i = 0; i < n; ++i)
    if (!near[i].empty() || !revisit[i].empty()) anchors.push_back(static_cast<std::uint32_t>(i));
  if (anchors.empty()) throw Error("sgpr training: no frame has a positive within the positive distance");

  torch::set_num_threads(1);
  torch::manual_seed(config.seed);
  SgprNet net(config.network, false);
  load_weights(*net, SgprMethod::random_init(config.seed, config.network));
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(config.lr).weight_decay(config.weight_decay));
  SplitMix64 rng(config.seed ^ 0x5a9e7ULL);
  const double n2 = config.negative_distance * config.negative_distance;
  auto normal = [&] {  // Box-Muller
    const double u = std::max(rng.uniform(), 1e-300), v = rng.uniform();
    return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
  };
  // A frame's graph, a random version, turned by a random yaw and jittered.
  auto sample = [&](std::uint32_t f) {
    const auto& versions = set.graphs[f];
    std::vector<Node> g = versions[rng.below(versions.size())];
    const double yaw = 2 * M_PI * rng.uniform(), cs = std::cos(yaw), sn = std::sin(yaw);
    for (auto& node : g) {
      const Eigen::Vector3f c = node.centroid;
      node.centroid.x() = static_cast<float>(cs * c.x() - sn * c.y());
      node.centroid.y() = static_cast<float>(sn * c.x() + cs * c.y());
      for (int a = 0; a < 3; ++a)
        node.centroid[a] += static_cast<float>(config.jitter * std::clamp(normal(), -5.0, 5.0));
    }
    return g;
  };

  net->eval();
  SgprTrainResult result(export_weights(*net));
  auto checkpoint = [&](int step, double seconds, double loss) {
    net->eval();
    result.add(export_weights(*net), step, seconds, loss, validate, on_checkpoint);
    net->train();
  };
  checkpoint(0, 0.0, 0.0);
  const int max_nodes = config.network.graph.max_nodes;
  train::train_in_rounds(config.max_checkpoints, config.steps_per_checkpoint, config.time_budget_s, [&] {
    std::vector<std::vector<Node>> a, b;
    std::vector<float> target;
    while (static_cast<int>(a.size()) < config.batch) {
      const std::uint32_t i = anchors[rng.below(anchors.size())];
      std::uint32_t j = 0;
      const bool positive = static_cast<int>(a.size()) % 2 == 0;
      if (positive) {
        const bool far = !revisit[i].empty() && (near[i].empty() || rng.uniform() < config.revisit_fraction);
        const auto& list = far ? revisit[i] : near[i];
        j = list[rng.below(list.size())];
      } else {
        const auto& frames = of_drive[set.drive[i]];
        bool found = false;
        for (int tries = 0; tries < 50 && !found; ++tries) {
          j = frames[rng.below(frames.size())];
          found = (set.position[i] - set.position[j]).squaredNorm() > n2;
        }
        if (!found) continue;
      }
      a.push_back(sample(i));
      b.push_back(sample(j));
      target.push_back(positive ? 1.f : 0.f);
    }
    std::vector<const std::vector<Node>*> all;
    for (const auto& g : a) all.push_back(&g);
    for (const auto& g : b) all.push_back(&g);
    const auto e = net->embed(batch_input(all, max_nodes));
    const auto B = static_cast<std::int64_t>(a.size());
    const auto ea = e.slice(0, 0, B), eb = e.slice(0, B, 2 * B);
    const auto pred = torch::cat({net->head(ea, eb), net->head(eb, ea)});
    auto t = torch::from_blob(target.data(), {B}, torch::kFloat32).clone();
    const auto loss = F::binary_cross_entropy_with_logits(pred, torch::cat({t, t}));
    opt.zero_grad();
    loss.backward();
    opt.step();
    return loss.item<double>();
  }, checkpoint);
  return result;
}

}  // namespace dsc::sgpr
