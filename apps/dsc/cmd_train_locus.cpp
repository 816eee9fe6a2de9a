// dsc train-locus: Locus's segment network on the segments of simulated drives, checkpoints
// scored by Locus-SP's F1max on the validation drive (models/locus.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "train_drives.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/locus_train.hpp"
#include "dsc/train.hpp"

namespace {

namespace fs = std::filesystem;
namespace lc = dsc::locus;

struct Args {
  dsc::cli::TrainDrives d;
  lc::LocusTrainConfig cfg;
  int max_frame_gap = 10;
  std::string out = "train-locus-out";
};

int run(const Args& a) {
  if (a.d.stride < 1 || a.d.val_stride < 1 || a.max_frame_gap < 1)
    throw dsc::Error("--stride, --val-stride and --max-frame-gap must be >= 1");
  const lc::LocusConfig& net = a.cfg.network;
  net.validate();
  fs::create_directories(a.out);
  // Training segments: every stride-th frame of each drive; frame ids drive * 10^7 + frame, so
  // no pair crosses drives.
  lc::SegmentSet set;
  const auto drives = a.d.drives();
  for (std::size_t d = 0; d < drives.size(); ++d) {
    const auto drive = a.d.training(drives[d]);
    const std::size_t before = set.size();
    for (const std::size_t i : drive.frames)
      set.add_frame(static_cast<std::uint32_t>(d * 10000000 + i),
                    lc::segment_cloud(drive.src.source->frame(i), net.segmentation), drive.poses[i], net);
    std::fprintf(stderr, "sim-%s (world %llu): %zu frames, %zu segments\n", drives[d].c_str(),
                 static_cast<unsigned long long>(a.d.sim_seed), drive.frames.size(), set.size() - before);
  }
  lc::PairConfig pc;
  pc.max_frame_gap = a.max_frame_gap;
  const auto pairs = lc::same_object_pairs(set, pc);
  std::fprintf(stderr, "%zu segments, %zu same-object pairs\n", set.size(), pairs.size());

  // Validation: the protocol pairs of the validation drive at val_stride, segments cut once.
  const auto vsrc = a.d.open(a.d.val, a.d.val_seed);
  dsc::eval::GroundTruthConfig gt;
  const auto vpairs = dsc::train::protocol_validation_pairs(vsrc.source->trajectory(), gt, a.d.val_stride);
  std::map<std::uint32_t, std::vector<lc::Segment>> vsegs;
  for (const auto f : dsc::eval::frames_of(vpairs)) vsegs[f] = lc::segment_cloud(vsrc.source->frame(f), net.segmentation);
  std::size_t positives = 0;
  for (const auto& p : vpairs) positives += p.label;
  std::fprintf(stderr, "validation %s (world %llu): %zu frames, %zu pairs (%zu positive)\n", a.d.val.c_str(),
               static_cast<unsigned long long>(a.d.val_seed), vsegs.size(), vpairs.size(), positives);
  auto validate = [&](const lc::LocusMethod& m) {
    std::map<std::uint32_t, dsc::Descriptor> desc;
    for (const auto& [f, segs] : vsegs) {
      dsc::Descriptor d;
      d.values = m.describe_segments(segs);
      d.aux = {d.values.empty() ? 0.f : 1.f};
      if (d.values.empty()) d.values.assign(static_cast<std::size_t>(net.feature_dim) * net.feature_dim, 0.f);
      desc[f] = std::move(d);
    }
    std::vector<double> scores;
    std::vector<int> labels;
    for (const auto& p : vpairs) {
      scores.push_back(m.similarity(desc.at(p.query), desc.at(p.database)));
      labels.push_back(p.label);
    }
    return dsc::eval::pair_metrics(scores, labels).f1_max;
  };

  dsc::cli::CheckpointLog log(a.out);
  return log.finish(lc::train_locus(a.cfg, set, pairs, validate, [&](const lc::LocusCheckpoint& c) { log.add(c); }));
}

}  // namespace

DSC_COMMAND("train-locus", "Train Locus's segment network on simulated drives (models/locus.md)", [](CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->d.add_options(sub);
  sub.add_option("--max-frame-gap", a->max_frame_gap, "same-object pairs from frames at most N apart")->capture_default_str();
  sub.add_option("--batch", a->cfg.batch, "pairs per step")->capture_default_str();
  sub.add_option("--lr", a->cfg.lr, "Adam learning rate")->capture_default_str();
  sub.add_option("--temperature", a->cfg.temperature, "InfoNCE temperature")->capture_default_str();
  sub.add_option("--steps-per-checkpoint", a->cfg.steps_per_checkpoint, "steps between validations")->capture_default_str();
  sub.add_option("--max-checkpoints", a->cfg.max_checkpoints, "at most this many")->capture_default_str();
  sub.add_option("--time-budget", a->cfg.time_budget_s, "seconds of training (validation excluded)")->capture_default_str();
  sub.add_option("--seed", a->cfg.seed, "weights and batches")->capture_default_str();
  sub.add_option("--out", a->out, "output folder: best.dscm, train_log.csv")->capture_default_str();
  return [a] { return run(*a); };
});
