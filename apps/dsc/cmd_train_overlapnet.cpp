// dsc train-overlapnet: OverlapNet on the range images of simulated drives, with the overlap and
// yaw computed from the poses and scans; checkpoints scored on the validation drive
// (models/overlapnet.md).
#include <cstdio>
#include <filesystem>
#include <map>

#include "train_drives.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/harness.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/overlapnet_train.hpp"
#include "dsc/train.hpp"

namespace {

namespace fs = std::filesystem;
namespace ov = dsc::overlapnet;

struct Args {
  dsc::cli::TrainDrives d;
  int threads = 2;
  ov::OverlapNetTrainConfig cfg;
  std::string out = "train-overlapnet-out";
};

int run(const Args& a) {
  if (a.d.stride < 1 || a.d.val_stride < 1) throw dsc::Error("--stride and --val-stride must be >= 1");
  a.cfg.validate();
  const ov::OverlapNetConfig& net = a.cfg.network;
  fs::create_directories(a.out);

  ov::ScanSet set;
  const auto drives = a.d.drives();
  for (std::size_t d = 0; d < drives.size(); ++d) {
    const auto drive = a.d.training(drives[d]);
    const auto& frames = drive.frames;
    std::vector<ov::RangeImage> images(frames.size());
    dsc::eval::parallel_for(frames.size(), a.threads, [&](std::size_t k) {
      images[k] = ov::range_image(drive.src.source->frame(frames[k]), net.range);
    });
    for (std::size_t k = 0; k < frames.size(); ++k)
      set.add(static_cast<std::uint32_t>(d), static_cast<std::uint32_t>(frames[k]),
              Eigen::Isometry3d(drive.poses[frames[k]]), std::move(images[k]));
    std::fprintf(stderr, "sim-%s (world %llu): %zu frames\n", drives[d].c_str(),
                 static_cast<unsigned long long>(a.d.sim_seed), frames.size());
  }

  // Validation: the protocol pairs of the validation drive, each frame's features made once per
  // checkpoint, the pair scored by the delta head (query first).
  const auto vsrc = a.d.open(a.d.val, a.d.val_seed);
  dsc::eval::GroundTruthConfig gt;
  const auto vpairs = dsc::train::protocol_validation_pairs(vsrc.source->trajectory(), gt, a.d.val_stride);
  if (vpairs.empty())
    throw dsc::Error("the validation drive " + a.d.val + " has no protocol pairs over every " +
                     std::to_string(a.d.val_stride) + "th frame (--val-stride)");
  const auto vframes = dsc::eval::frames_of(vpairs);
  std::vector<std::vector<float>> vinputs(vframes.size());
  dsc::eval::parallel_for(vframes.size(), a.threads, [&](std::size_t k) {
    vinputs[k] = ov::network_input(ov::range_image(vsrc.source->frame(vframes[k]), net.range), net.range);
  });
  std::map<std::uint32_t, std::size_t> slot;
  for (std::size_t k = 0; k < vframes.size(); ++k) slot[vframes[k]] = k;
  std::size_t positives = 0;
  for (const auto& p : vpairs) positives += p.label;
  std::fprintf(stderr, "validation %s (world %llu): %zu frames, %zu pairs (%zu positive)\n", a.d.val.c_str(),
               static_cast<unsigned long long>(a.d.val_seed), vframes.size(), vpairs.size(), positives);
  auto validate = [&](const ov::OverlapNetMethod& m) {
    std::vector<ov::Features> f(vframes.size());
    dsc::eval::parallel_for(vframes.size(), a.threads, [&](std::size_t k) { f[k] = m.leg(vinputs[k]); });
    std::vector<double> scores(vpairs.size());
    std::vector<int> labels(vpairs.size());
    dsc::eval::parallel_for(vpairs.size(), a.threads, [&](std::size_t k) {
      scores[k] = m.overlap_head(f[slot.at(vpairs[k].query)], f[slot.at(vpairs[k].database)]);
      labels[k] = vpairs[k].label;
    });
    return dsc::eval::pair_metrics(scores, labels).f1_max;
  };

  dsc::cli::CheckpointLog log(a.out);
  return log.finish(ov::train_overlapnet(a.cfg, set, validate, [&](const ov::OverlapNetCheckpoint& c) { log.add(c); }));
}

}  // namespace

DSC_COMMAND("train-overlapnet", "Train OverlapNet on simulated drives (models/overlapnet.md)", [](CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->d.add_options(sub);
  sub.add_option("--threads", a->threads, "threads making the range images, validating and training (LibTorch)")
      ->capture_default_str();
  sub.add_option("--batch", a->cfg.batch, "pairs per step")->capture_default_str();
  sub.add_option("--lr", a->cfg.lr, "Adam learning rate")->capture_default_str();
  sub.add_option("--yaw-weight", a->cfg.yaw_weight, "weight of the correlation head's yaw loss")->capture_default_str();
  sub.add_option("--steps-per-checkpoint", a->cfg.steps_per_checkpoint, "steps between validations")->capture_default_str();
  sub.add_option("--max-checkpoints", a->cfg.max_checkpoints, "at most this many")->capture_default_str();
  sub.add_option("--time-budget", a->cfg.time_budget_s, "seconds of training (validation excluded)")->capture_default_str();
  sub.add_option("--seed", a->cfg.seed, "weights, pairs and turns")->capture_default_str();
  sub.add_option("--out", a->out, "output folder: best.dscm, train_log.csv")->capture_default_str();
  return [a] { a->cfg.threads = a->threads; return run(*a); };
});
