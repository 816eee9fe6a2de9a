// PointNetVLAD's trainer: train()'s tuples, loss, schedule, mining and validation on prepared
// points (dsc/train.hpp, train_pointnetvlad).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dsc/distance.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/harness.hpp"
#include "dsc/splitmix64.hpp"
#include "dsc/train.hpp"
#include "plot.hpp"
#include "pointnetvlad_net.hpp"
#include "train_common.hpp"

namespace dsc::train {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Descriptors of prepared inputs on the method's fast path, on as many threads as the torch
// forward uses (set_num_threads).
std::vector<std::vector<float>> describe_all(const PointNetVladMethod& m, const std::vector<const float*>& inputs) {
  std::vector<std::vector<float>> out(inputs.size());
  eval::parallel_for(inputs.size(), torch::get_num_threads(),
                     [&](std::size_t i) { out[i] = std::move(m.describe_inputs({inputs[i]}).front()); });
  return out;
}
}  // namespace

AugmentParams augment_points(std::vector<float>& pts, const AugmentConfig& config, std::uint64_t seed) {
  AugmentParams p;
  SplitMix64 rng(seed);
  const std::size_t n = pts.size() / 3;
  if (rng.uniform() < config.yaw_probability) {
    p.yaw = (2 * rng.uniform() - 1) * config.yaw_max_deg * kPi / 180.0;
    const float c = static_cast<float>(std::cos(p.yaw)), s = static_cast<float>(std::sin(p.yaw));
    for (std::size_t i = 0; i < n; ++i) {
      const float x = pts[3 * i], y = pts[3 * i + 1];
      pts[3 * i] = c * x - s * y;
      pts[3 * i + 1] = s * x + c * y;
    }
  }
  if (rng.uniform() < config.occlusion_probability) {
    p.occluded = true;
    p.occlusion_start = 2 * kPi * rng.uniform();
    const double width = config.occlusion_width_deg * kPi / 180.0;
    std::vector<std::size_t> inside, outside;
    for (std::size_t i = 0; i < n; ++i) {
      double a = std::atan2(pts[3 * i + 1], pts[3 * i]) - p.occlusion_start;
      a -= 2 * kPi * std::floor(a / (2 * kPi));
      (a < width ? inside : outside).push_back(i);
    }
    if (!outside.empty()) {
      for (std::size_t i : inside) {
        const std::size_t from = outside[rng.below(outside.size())];
        std::copy(pts.begin() + static_cast<std::ptrdiff_t>(3 * from), pts.begin() + static_cast<std::ptrdiff_t>(3 * from + 3),
                  pts.begin() + static_cast<std::ptrdiff_t>(3 * i));
      }
      p.dropped = static_cast<int>(inside.size());
    }
  }
  return p;
}

eval::PairMetrics validate(const PointNetVladMethod& method, const PointValidationSet& validation) {
  if (validation.pairs.empty()) throw Error("validation: no pairs");
  const std::vector<std::uint32_t> frames = eval::frames_of(validation.pairs);
  std::vector<const float*> inputs;
  for (std::uint32_t f : frames) inputs.push_back(validation.seq.frame(f));
  const auto desc = describe_all(method, inputs);
  std::vector<double> scores;
  std::vector<int> labels;
  for (const auto& p : validation.pairs) {
    const auto a = static_cast<std::size_t>(std::lower_bound(frames.begin(), frames.end(), p.query) - frames.begin());
    const auto b = static_cast<std::size_t>(std::lower_bound(frames.begin(), frames.end(), p.database) - frames.begin());
    scores.push_back(-l2_distance(desc[a].data(), desc[b].data(), desc[a].size()));
    labels.push_back(p.label);
  }
  return eval::pair_metrics(scores, labels);
}

TrainResult train_pointnetvlad(const TrainConfig& config, const std::vector<SequencePoints>& training,
                               const PointValidationSet* validation, const ProgressFn& progress) {
  config.pointnetvlad.validate();
  if (config.epochs < 1 || config.tuples_per_epoch < 1 || config.tuples_per_step < 1)
    throw Error("training: epochs, tuples per epoch and tuples per step must be positive");
  if (config.out_dir.empty()) throw Error("training: no output folder");
  if (config.resume || config.average_last > 0)
    throw Error("training: PointNetVLAD keeps no checkpoint to resume and no weight average");
  const int num_points = config.pointnetvlad.input.num_points;
  for (const auto& s : training)
    if (s.num_points != num_points)
      throw Error("training: points of " + s.name + " are not " + std::to_string(num_points) + " per frame");
  set_num_threads(config.threads);

  std::vector<SequenceFeatures> gt;
  for (const auto& s : training) gt.push_back(ground_truth_only(s));
  const TrainingSet set(&gt, config.tuples);
  auto input_of = [&](const FrameRef& r) { return training[static_cast<std::size_t>(r.seq)].frame(static_cast<std::size_t>(r.frame)); };
  const int tuples_per_epoch = std::min<int>(config.tuples_per_epoch, static_cast<int>(set.queries().size()));
  const int steps_per_epoch = (tuples_per_epoch + config.tuples_per_step - 1) / config.tuples_per_step;
  const std::int64_t total_steps = static_cast<std::int64_t>(steps_per_epoch) * config.epochs;
  const int per_tuple = config.tuples.num_positives + config.tuples.num_negatives + 2;
  const std::size_t per_input = 3 * static_cast<std::size_t>(num_points);
  fs::create_directories(config.out_dir);

  model::PnvNet net(config.pointnetvlad);
  net->reset_parameters(config.seed);
  torch::optim::Adam opt(net->parameters(),
                         torch::optim::AdamOptions(config.learning_rate).weight_decay(config.weight_decay));

  TrainResult result;
  result.best_model = config.out_dir / "best.dscm";
  result.last_model = config.out_dir / "last.dscm";
  std::vector<float> step_losses;
  const auto run_start = Clock::now();
  double last_epoch_seconds = 0;
  for (int epoch = 0; epoch < config.epochs; ++epoch) {
    if (stop_before_epoch(config, epoch, 0, run_start, last_epoch_seconds)) break;
    const auto epoch_start = Clock::now();
    EpochStats st;
    st.epoch = epoch + 1;
    const auto E = static_cast<std::uint64_t>(epoch);
    const std::vector<std::size_t> order = epoch_queries(config, set, epoch, tuples_per_epoch);
    const auto hard = mine_hard_negatives(config, set, epoch, order, [&](const std::vector<FrameRef>& refs) {
      std::vector<const float*> inputs;
      for (const FrameRef& r : refs) inputs.push_back(input_of(r));
      return describe_all(model::make_pointnetvlad_method(*net), inputs);
    }, st.mining_seconds);


    net->train();
    const auto train_start = Clock::now();
    StepTally tally;
    for (int step = 0; step < steps_per_epoch; ++step) {
      const std::int64_t global_step = static_cast<std::int64_t>(epoch) * steps_per_epoch + step;
      st.learning_rate = scheduled_lr(config, global_step, total_steps);
      set_lr(opt, st.learning_rate);
      const auto step_start = Clock::now();
      const int b0 = step * config.tuples_per_step;
      const int b1 = std::min(tuples_per_epoch, b0 + config.tuples_per_step);
      auto batch = torch::empty({static_cast<std::int64_t>((b1 - b0) * per_tuple), num_points, 3}, torch::kFloat32);
      float* pb = batch.data_ptr<float>();
      std::size_t row = 0;
      std::vector<float> pts(per_input);
      for (int b = b0; b < b1; ++b) {
        const auto ub = static_cast<std::size_t>(b);
        std::mt19937_64 rng(mix_seed(config.seed, E, 12, ub));
        const std::vector<FrameRef> refs = tuple_frames(set.make_tuple(order[ub], hard[ub], rng));
        for (std::size_t slot = 0; slot < refs.size(); ++slot, ++row) {
          const float* src = input_of(refs[slot]);
          pts.assign(src, src + per_input);
          augment_points(pts, config.augment, mix_seed(config.seed, E, 13, ub * 64 + slot));
          std::copy(pts.begin(), pts.end(), pb + row * per_input);
        }
      }
      const auto forward_start = Clock::now();
      st.prep_seconds += std::chrono::duration<double>(forward_start - step_start).count();
      optimise(opt, tuple_loss(net->forward(batch), b1 - b0, config), forward_start, st, tally, step_losses);
      report_step(progress, config, epoch, global_step, total_steps, tally, train_start);
    }
    close_epoch(st, tally, train_start);
    st.mean_nodes = num_points;

    const auto val_start = Clock::now();
    if (validation && !validation->pairs.empty()) {
      const eval::PairMetrics m = validate(model::make_pointnetvlad_method(*net), *validation);
      st.val_f1 = m.f1_max;
      st.val_ep = m.ep;
    }
    st.val_seconds = seconds_since(val_start);
    keep_best_and_last(st, validation != nullptr, result.best_val_f1, result.best_epoch, result.best_model,
                       result.last_model, [&](const fs::path& p) { model::save_pointnetvlad(p, *net); }, epoch_start,
                       last_epoch_seconds);
    result.epochs.push_back(st);
    write_log_csv(config.out_dir / "train_log.csv", result.epochs);
    write_curve_png(config.out_dir / "train_curve.png", result.epochs, step_losses);
  }
  return result;
}

}  // namespace dsc::train
