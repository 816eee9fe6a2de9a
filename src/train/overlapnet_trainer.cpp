// OverlapNet in LibTorch: the layers of OverlapNetMethod's plain forward, trained on pairs of
// simulated frames with the overlap and yaw computed from their poses (dsc/overlapnet_train.hpp).
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "dsc/error.hpp"
#include "dsc/overlapnet_train.hpp"
#include "dsc/splitmix64.hpp"
#include "rounds.hpp"

namespace dsc::overlapnet {

namespace {

namespace F = torch::nn::functional;

struct OverlapNetTorchImpl : torch::nn::Module {
  explicit OverlapNetTorchImpl(const OverlapNetConfig& c) : config(c) {
    int in = input_channels(c.range);
    for (std::size_t i = 0; i < c.leg.size(); ++i) {
      const auto& l = c.leg[i];
      leg.push_back(register_module("leg" + std::to_string(i + 1),
                                    torch::nn::Conv2d(torch::nn::Conv2dOptions(in, l.out, {l.kh, l.kw}).stride({l.sh, l.sw}))));
      in = l.out;
    }
    head1 = register_module("head1", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, c.head1, {1, c.block}).stride({1, c.block})));
    head2 = register_module("head2", torch::nn::Conv2d(torch::nn::Conv2dOptions(c.head1, c.head2, {c.block, 1}).stride({c.block, 1})));
    head3 = register_module("head3", torch::nn::Conv2d(torch::nn::Conv2dOptions(c.head2, c.head3, 3)));
    const int n3 = c.blocks() - 2;
    fc = register_module("fc", torch::nn::Linear(c.head3 * n3 * n3, 1));
  }

  // x: N x C x rows x cols -> N x channels x columns.
  torch::Tensor features(torch::Tensor x) {
    for (std::size_t i = 0; i < leg.size(); ++i) {
      const int pad = config.leg[i].kw / 2;
      if (pad > 0) x = F::pad(x, F::PadFuncOptions({pad, pad, 0, 0}).mode(torch::kCircular));
      x = torch::relu(leg[i](x));
    }
    return x.squeeze(2);
  }

  // a, b: N x C x W -> N overlap logits.
  torch::Tensor overlap_logit(const torch::Tensor& a, const torch::Tensor& b) {
    const auto delta = (a.unsqueeze(3) - b.unsqueeze(2)).abs();  // N x C x W(i) x W(j)
    auto h = head1(delta);
    h = torch::relu(head2(h));
    h = torch::relu(head3(h));
    return fc(h.flatten(1)).squeeze(1);
  }

  // N x W: corr[s] = sum_i,c a(c, i) b(c, i + s) / W.
  torch::Tensor correlation(const torch::Tensor& a, const torch::Tensor& b) {
    const auto W = a.size(2);
    const auto i = torch::arange(W, torch::kLong);
    const auto idx = (i.unsqueeze(0) + i.unsqueeze(1)).remainder(W);  // [s][i] = (i + s) mod W
    const auto bg = b.index_select(2, idx.flatten()).view({b.size(0), b.size(1), W, W});
    return torch::einsum("nci,ncsi->ns", {a, bg}) / static_cast<double>(W);
  }

  OverlapNetConfig config;
  std::vector<torch::nn::Conv2d> leg;
  torch::nn::Conv2d head1{nullptr}, head2{nullptr}, head3{nullptr};
  torch::nn::Linear fc{nullptr};
};
TORCH_MODULE(OverlapNetTorch);

std::vector<torch::Tensor> parameters_in_file_order(OverlapNetTorchImpl& net) {
  std::vector<torch::Tensor> p;
  for (auto& l : net.leg) p.insert(p.end(), {l->weight, l->bias});
  for (auto* m : {&net.head1, &net.head2, &net.head3}) p.insert(p.end(), {(*m)->weight, (*m)->bias});
  p.insert(p.end(), {net.fc->weight, net.fc->bias});
  return p;
}

void load_weights(OverlapNetTorchImpl& net, const OverlapNetMethod& m) {
  torch::NoGradGuard no_grad;
  auto p = parameters_in_file_order(net);
  const auto& t = m.tensors();
  for (std::size_t i = 0; i < p.size(); ++i)
    p[i].copy_(torch::from_blob(const_cast<float*>(t[i].data.data()), p[i].sizes(), torch::kFloat32));
}

OverlapNetMethod export_weights(OverlapNetTorchImpl& net) {
  const auto shapes = overlapnet_tensor_shapes(net.config);
  const auto p = parameters_in_file_order(net);
  std::vector<OverlapNetTensor> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto c = p[i].detach().contiguous();
    out.push_back({shapes[i].first, shapes[i].second, std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel())});
  }
  return OverlapNetMethod(net.config, std::move(out));
}

torch::Tensor stack_inputs(const std::vector<std::vector<float>>& inputs, const RangeConfig& c) {
  const auto N = static_cast<std::int64_t>(inputs.size());
  auto x = torch::empty({N, input_channels(c), c.rows, c.cols});
  for (std::int64_t n = 0; n < N; ++n)
    std::copy(inputs[n].begin(), inputs[n].end(), x.data_ptr<float>() + n * x.stride(0));
  return x;
}

double yaw_of(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

}  // namespace

void ScanSet::add(std::uint32_t drive_id, std::uint32_t frame_index, const Eigen::Isometry3d& sensor_pose, RangeImage image) {
  images.push_back(std::move(image));
  pose.push_back(sensor_pose);
  drive.push_back(drive_id);
  index.push_back(frame_index);
}

void OverlapNetTrainConfig::validate() const {
  network.validate();
  if (batch < 1 || !(lr > 0) || steps_per_checkpoint < 1 || !(near_distance > 0) || threads < 1 ||
      !(near_fraction >= 0 && near_fraction <= 1) || !(revisit_fraction >= 0 && revisit_fraction <= 1) ||
      !(yaw_weight >= 0))
    throw Error("overlapnet training: batch >= 1, lr > 0, steps_per_checkpoint >= 1, near_distance > 0, threads >= 1, "
                "near_fraction and revisit_fraction in [0, 1], yaw_weight >= 0 needed");
}

std::vector<float> turned_input(const RangeImage& image, const RangeConfig& config, int columns) {
  const std::vector<float> in = network_input(image, config);
  const int R = config.rows, W = config.cols;
  const int shift = ((columns % W) + W) % W;
  std::vector<float> out(in.size());
  const std::size_t channels = in.size() / (static_cast<std::size_t>(R) * W);
  for (std::size_t ch = 0; ch < channels; ++ch)
    for (int r = 0; r < R; ++r) {
      const float* src = in.data() + (ch * R + r) * W;
      float* dst = out.data() + (ch * R + r) * W;
      for (int c = 0; c < W; ++c) dst[(c + shift) % W] = src[c];
    }
  const double a = -2 * M_PI * columns / W, cs = std::cos(a), sn = std::sin(a);
  const std::size_t P = static_cast<std::size_t>(R) * W;
  for (std::size_t p = 0; p < P; ++p) {
    const float x = out[P + p], y = out[2 * P + p];
    out[P + p] = static_cast<float>(cs * x - sn * y);
    out[2 * P + p] = static_cast<float>(sn * x + cs * y);
  }
  return out;
}

std::vector<double> torch_forward(const OverlapNetMethod& method, const std::vector<float>& input_a,
                                  const std::vector<float>& input_b) {
  torch::NoGradGuard no_grad;
  OverlapNetTorch net(method.config());
  load_weights(*net, method);
  const auto f = net->features(stack_inputs({input_a, input_b}, method.config().range));
  const auto a = f.slice(0, 0, 1), b = f.slice(0, 1, 2);
  std::vector<double> out{torch::sigmoid(net->overlap_logit(a, b)).item<double>()};
  const auto corr = net->correlation(a, b).contiguous();
  for (std::int64_t s = 0; s < corr.size(1); ++s) out.push_back(corr[0][s].item<double>());
  return out;
}

OverlapNetTrainResult train_overlapnet(const OverlapNetTrainConfig& config, const ScanSet& scans,
                                       const std::function<double(const OverlapNetMethod&)>& validate,
                                       const std::function<void(const OverlapNetCheckpoint&)>& on_checkpoint) {
  config.validate();
  const OverlapNetConfig& net_config = config.network;
  const std::size_t n = scans.size();
  if (n < 2) throw Error("overlapnet training: at least two frames needed");
  // Near frames and revisits of each frame, and the frames of each drive.
  std::vector<std::vector<std::uint32_t>> near(n), revisit(n), of_drive;
  const double d2 = config.near_distance * config.near_distance;
  for (std::size_t i = 0; i < n; ++i) {
    if (scans.drive[i] >= of_drive.size()) of_drive.resize(scans.drive[i] + 1);
    of_drive[scans.drive[i]].push_back(static_cast<std::uint32_t>(i));
  }
  for (const auto& frames : of_drive)
    for (const auto i : frames)
      for (const auto j : frames) {
        if (i == j || (scans.pose[i].translation() - scans.pose[j].translation()).squaredNorm() > d2) continue;
        const auto gap = std::abs(static_cast<long long>(scans.index[i]) - static_cast<long long>(scans.index[j]));
        (gap > config.revisit_gap ? revisit[i] : near[i]).push_back(j);
      }

  const RangeConfig& rc = net_config.range;
  int stride = 1;  // the leg's column stride: turns by its multiples roll the features exactly
  for (const auto& l : net_config.leg) stride *= l.sw;
  const int W = net_config.feature_columns();

  torch::set_num_threads(config.threads);
  torch::manual_seed(config.seed);
  OverlapNetTorch net(net_config);
  load_weights(*net, OverlapNetMethod::random_init(config.seed, net_config));
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(config.lr));
  SplitMix64 rng(config.seed ^ 0x0e71a9ULL);

  OverlapNetTrainResult result(export_weights(*net));
  auto checkpoint = [&](int step, double seconds, double loss) {
    net->eval();
    result.add(export_weights(*net), step, seconds, loss, validate, on_checkpoint);
    net->train();
  };
  checkpoint(0, 0.0, 0.0);
  train::train_in_rounds(config.max_checkpoints, config.steps_per_checkpoint, config.time_budget_s, [&] {
    std::vector<std::vector<float>> inputs_a, inputs_b;
    std::vector<float> overlap;
    std::vector<std::int64_t> shift;
    std::vector<float> yaw_mask;
    while (static_cast<int>(inputs_a.size()) < config.batch) {
      const auto i = static_cast<std::uint32_t>(rng.below(n));
      std::uint32_t j = i;
      if (rng.uniform() < config.near_fraction && (!near[i].empty() || !revisit[i].empty())) {
        const bool far = !revisit[i].empty() && (near[i].empty() || rng.uniform() < config.revisit_fraction);
        const auto& list = far ? revisit[i] : near[i];
        j = list[rng.below(list.size())];
      } else {
        const auto& frames = of_drive[scans.drive[i]];
        j = frames[rng.below(frames.size())];
      }
      const Eigen::Isometry3d j_from_i = scans.pose[j].inverse() * scans.pose[i];
      const double o = ground_truth_overlap(scans.images[i], scans.images[j], j_from_i, rc);
      const int turns = rc.cols / stride;
      const int ra = static_cast<int>(rng.below(static_cast<std::uint64_t>(turns))) * stride;
      const int rb = static_cast<int>(rng.below(static_cast<std::uint64_t>(turns))) * stride;
      // The yaw of j's sensor in i's frame, after the turns, as a feature-column shift.
      const double yaw = yaw_of((scans.pose[i].inverse() * scans.pose[j]).rotation()) + 2 * M_PI * (rb - ra) / rc.cols;
      const auto s = static_cast<std::int64_t>(std::lround(yaw * W / (2 * M_PI)));
      inputs_a.push_back(turned_input(scans.images[i], rc, ra));
      inputs_b.push_back(turned_input(scans.images[j], rc, rb));
      overlap.push_back(static_cast<float>(o));
      shift.push_back(((s % W) + W) % W);
      yaw_mask.push_back(o >= config.yaw_min_overlap ? 1.f : 0.f);
    }
    const auto B = static_cast<std::int64_t>(inputs_a.size());
    std::vector<std::vector<float>> all = std::move(inputs_a);
    for (auto& x : inputs_b) all.push_back(std::move(x));
    const auto f = net->features(stack_inputs(all, rc));
    const auto a = f.slice(0, 0, B), b = f.slice(0, B, 2 * B);
    const auto target = torch::from_blob(overlap.data(), {B}, torch::kFloat32).clone();
    auto loss = F::binary_cross_entropy_with_logits(net->overlap_logit(a, b), target);
    const auto mask = torch::from_blob(yaw_mask.data(), {B}, torch::kFloat32).clone();
    if (config.yaw_weight > 0 && mask.sum().item<float>() > 0) {
      const auto logp = torch::log_softmax(net->correlation(a, b), 1);
      const auto idx = torch::from_blob(shift.data(), {B, 1}, torch::kLong).clone();
      const auto nll = -logp.gather(1, idx).squeeze(1);
      loss = loss + config.yaw_weight * (nll * mask).sum() / mask.sum();
    }
    opt.zero_grad();
    loss.backward();
    opt.step();
    return loss.item<double>();
  }, checkpoint);
  return result;
}

}  // namespace dsc::overlapnet
