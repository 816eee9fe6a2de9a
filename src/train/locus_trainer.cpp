// Locus's segment network in LibTorch: the same layers as LocusMethod's plain forward, trained
// with InfoNCE on pairs of the same object seen in nearby frames (dsc/locus_train.hpp).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <unordered_set>

#include "dsc/error.hpp"
#include "dsc/locus_train.hpp"
#include "dsc/splitmix64.hpp"
#include "rounds.hpp"

namespace dsc::locus {

namespace {

struct LocusNetImpl : torch::nn::Module {
  explicit LocusNetImpl(const LocusConfig& c)
      : conv1(register_module("conv1", torch::nn::Conv3d(torch::nn::Conv3dOptions(1, c.conv1, 3).padding(1)))),
        conv2(register_module("conv2", torch::nn::Conv3d(torch::nn::Conv3dOptions(c.conv1, c.conv2, 3).padding(1)))),
        fc1(register_module("fc1", torch::nn::Linear(c.flat_size(), c.hidden))),
        fc2(register_module("fc2", torch::nn::Linear(c.hidden, c.feature_dim))) {}

  // grid: N x 1 x Z x Y x X, extent: N x 3 -> N x feature_dim unit rows.
  torch::Tensor forward(const torch::Tensor& grid, const torch::Tensor& extent) {
    auto h = torch::max_pool3d(torch::relu(conv1(grid)), 2);
    h = torch::max_pool3d(torch::relu(conv2(h)), 2);
    h = torch::cat({h.flatten(1), extent / 10.0}, 1);
    h = fc2(torch::relu(fc1(h)));
    return torch::nn::functional::normalize(h, torch::nn::functional::NormalizeFuncOptions().p(2).dim(1).eps(1e-12));
  }

  torch::nn::Conv3d conv1;
  torch::nn::Conv3d conv2;
  torch::nn::Linear fc1;
  torch::nn::Linear fc2;
};
TORCH_MODULE(LocusNet);

void load_weights(LocusNetImpl& net, const LocusMethod& m) {
  torch::NoGradGuard no_grad;
  auto params = net.named_parameters();
  for (const auto& t : m.tensors()) {
    auto* p = params.find(t.name);
    if (!p) throw Error("locus trainer: no parameter " + t.name, Error::Kind::Internal);
    p->copy_(torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32));
  }
}

LocusMethod export_weights(LocusNetImpl& net, const LocusConfig& config) {
  auto params = net.named_parameters();
  std::vector<LocusTensor> out;
  for (const auto& [name, shape] : locus_tensor_shapes(config)) {
    const auto t = params[name].detach().contiguous();
    out.push_back({name, shape, std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel())});
  }
  return LocusMethod(config, std::move(out));
}

std::pair<torch::Tensor, torch::Tensor> batch_tensors(const std::vector<SegmentInput>& in, const LocusConfig& c) {
  const auto n = static_cast<std::int64_t>(in.size());
  auto grid = torch::empty({n, 1, c.grid_z, c.grid_y, c.grid_x});
  auto ext = torch::empty({n, 3});
  const std::size_t cells = static_cast<std::size_t>(c.grid_x) * c.grid_y * c.grid_z;
  for (std::int64_t i = 0; i < n; ++i) {
    std::copy(in[i].grid.begin(), in[i].grid.end(), grid.data_ptr<float>() + i * static_cast<std::int64_t>(cells));
    std::copy(in[i].extent.begin(), in[i].extent.end(), ext.data_ptr<float>() + 3 * i);
  }
  return {grid, ext};
}

int find(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return static_cast<int>(i);
}

}  // namespace

void SegmentSet::add_frame(std::uint32_t frame_index, const std::vector<Segment>& segments,
                           const Eigen::Matrix4d& lidar_to_world, const LocusConfig& config) {
  cells = config.grid_x * config.grid_y * config.grid_z;
  for (const auto& s : segments) {
    const SegmentInput in = segment_input(s, config);
    for (float v : in.grid) grids.push_back(v > 0.f ? 1 : 0);
    extents.push_back(in.extent);
    frame.push_back(frame_index);
    world_centroid.push_back((lidar_to_world * s.centroid.cast<double>().homogeneous()).head<3>().cast<float>());
    voxels.push_back(static_cast<std::uint32_t>(s.points.size()));
  }
}

SegmentInput SegmentSet::input(std::size_t i) const {
  SegmentInput in;
  in.grid.assign(grids.begin() + static_cast<std::ptrdiff_t>(i * cells),
                 grids.begin() + static_cast<std::ptrdiff_t>((i + 1) * cells));
  in.extent = extents[i];
  return in;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> same_object_pairs(const SegmentSet& set, const PairConfig& config) {
  // Segments of each frame (frames ascending as added).
  std::vector<std::pair<std::uint32_t, std::pair<std::size_t, std::size_t>>> frames;  // frame, [begin, end)
  for (std::size_t i = 0; i < set.size(); ++i) {
    if (frames.empty() || frames.back().first != set.frame[i]) frames.push_back({set.frame[i], {i, i}});
    frames.back().second.second = i + 1;
  }
  const float r2 = static_cast<float>(config.match_radius * config.match_radius);
  auto nearest = [&](std::size_t i, std::pair<std::size_t, std::size_t> range) {
    std::size_t best = range.first;
    float d = std::numeric_limits<float>::infinity();
    for (std::size_t j = range.first; j < range.second; ++j)
      if (const float e = (set.world_centroid[i] - set.world_centroid[j]).squaredNorm(); e < d) d = e, best = j;
    return std::pair{best, d};
  };
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t a = 0; a < frames.size(); ++a)
    for (std::size_t b = a + 1; b < frames.size() && frames[b].first <= frames[a].first + config.max_frame_gap; ++b) {
      const auto ra = frames[a].second, rb = frames[b].second;
      for (std::size_t i = ra.first; i < ra.second; ++i) {
        const auto [j, d] = nearest(i, rb);
        if (rb.first == rb.second || d > r2 || nearest(j, ra).first != i) continue;
        const double ratio = static_cast<double>(std::max(set.voxels[i], set.voxels[j])) /
                             std::max<std::uint32_t>(1, std::min(set.voxels[i], set.voxels[j]));
        if (ratio <= config.max_size_ratio) out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      }
    }
  return out;
}

std::vector<float> torch_segment_feature(const LocusMethod& method, const SegmentInput& input) {
  torch::NoGradGuard no_grad;
  LocusNet net(method.config());
  load_weights(*net, method);
  auto [g, e] = batch_tensors({input}, method.config());
  const auto f = net->forward(g, e).contiguous();
  return std::vector<float>(f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
}

LocusTrainResult train_locus(const LocusTrainConfig& config, const SegmentSet& segments,
                             const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
                             const std::function<double(const LocusMethod&)>& validate,
                             const std::function<void(const LocusCheckpoint&)>& on_checkpoint) {
  config.network.validate();
  if (config.batch < 2 || !(config.lr > 0) || !(config.temperature > 0) || config.steps_per_checkpoint < 1)
    throw Error("locus training: batch >= 2, lr > 0, temperature > 0, steps_per_checkpoint >= 1 needed");
  // Objects: segments joined by chains of pairs; a batch takes at most one pair of an object.
  std::vector<std::uint32_t> parent(segments.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& [i, j] : pairs) {
    const int a = find(parent, i), b = find(parent, j);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = static_cast<std::uint32_t>(std::min(a, b));
  }
  std::vector<int> object(pairs.size());
  std::unordered_set<int> objects;
  for (std::size_t p = 0; p < pairs.size(); ++p) objects.insert(object[p] = find(parent, pairs[p].first));
  if (static_cast<int>(objects.size()) < config.batch)
    throw Error("locus training: " + std::to_string(objects.size()) + " distinct objects in the pairs, fewer than a batch of " +
                std::to_string(config.batch));

  torch::set_num_threads(1);
  torch::manual_seed(config.seed);
  LocusNet net(config.network);
  load_weights(*net, LocusMethod::random_init(config.seed, config.network));
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(config.lr));
  SplitMix64 rng(config.seed ^ 0x10c05ULL);

  net->eval();
  LocusTrainResult result(export_weights(*net, config.network));
  auto checkpoint = [&](int step, double seconds, double loss) {
    net->eval();
    result.add(export_weights(*net, config.network), step, seconds, loss, validate, on_checkpoint);
    net->train();
  };
  checkpoint(0, 0.0, 0.0);
  const auto labels = torch::arange(config.batch, torch::kLong);
  train::train_in_rounds(config.max_checkpoints, config.steps_per_checkpoint, config.time_budget_s, [&] {
    std::vector<SegmentInput> a, b;
    std::unordered_set<int> used;
    while (static_cast<int>(a.size()) < config.batch) {
      const std::size_t p = rng.below(pairs.size());
      if (!used.insert(object[p]).second) continue;
      const bool swap = rng.uniform() < 0.5;
      a.push_back(segments.input(swap ? pairs[p].second : pairs[p].first));
      b.push_back(segments.input(swap ? pairs[p].first : pairs[p].second));
    }
    auto [ga, ea] = batch_tensors(a, config.network);
    auto [gb, eb] = batch_tensors(b, config.network);
    const auto za = net->forward(ga, ea), zb = net->forward(gb, eb);
    const auto logits = torch::matmul(za, zb.t()) / config.temperature;
    const auto loss = 0.5 * (torch::nn::functional::cross_entropy(logits, labels) +
                             torch::nn::functional::cross_entropy(logits.t(), labels));
    opt.zero_grad();
    loss.backward();
    opt.step();
    return loss.item<double>();
  }, checkpoint);
  return result;
}

}  // namespace dsc::locus
