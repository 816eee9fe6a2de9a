// dsc train-sgpr: SGPR's graph similarity network on the semantic graphs of simulated drives
// (exact and noisy labels), checkpoints scored on the validation drive (models/sgpr.md).
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "train_drives.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/harness.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/eval/perturb.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/sgpr_train.hpp"
#include "dsc/train.hpp"

namespace {

namespace fs = std::filesystem;
namespace sg = dsc::sgpr;

struct Args {
  dsc::cli::TrainDrives d;
  double label_noise = 0.1, label_confusion = 0.2;  // the noisy version of every frame (0, 0: none)
  int threads = 2;
  sg::SgprTrainConfig cfg;
  std::string out = "train-sgpr-out";
};

// A frame's graphs: exact labels, then (when asked) noisy ones.
std::vector<std::vector<sg::Node>> versions(const dsc::PointCloud& cloud, const dsc::eval::PerturbConfig& noise,
                                            std::uint64_t frame, const sg::GraphConfig& g) {
  std::vector<std::vector<sg::Node>> v{sg::semantic_graph(cloud, g)};
  if (noise.noisy_labels()) v.push_back(sg::semantic_graph(dsc::eval::perturb(cloud, noise, frame), g));
  return v;
}

int run(const Args& a) {
  if (a.d.stride < 1 || a.d.val_stride < 1) throw dsc::Error("--stride and --val-stride must be >= 1");
  for (const double f : {a.label_noise, a.label_confusion})
    if (!(f >= 0.0 && f <= 1.0)) throw dsc::Error("--label-noise and --label-confusion are fractions in [0, 1]");
  const sg::SgprConfig& net = a.cfg.network;
  net.validate();
  fs::create_directories(a.out);
  dsc::eval::PerturbConfig noise;
  noise.label_noise = a.label_noise;
  noise.label_confusion = a.label_confusion;

  sg::GraphSet set;
  const auto drives = a.d.drives();
  for (std::size_t d = 0; d < drives.size(); ++d) {
    const auto drive = a.d.training(drives[d]);
    const auto& frames = drive.frames;
    std::vector<std::vector<std::vector<sg::Node>>> graphs(frames.size());
    dsc::eval::PerturbConfig drive_noise = noise;
    drive_noise.seed = 1000 + d;
    dsc::eval::parallel_for(frames.size(), a.threads, [&](std::size_t k) {
      graphs[k] = versions(drive.src.source->frame(frames[k]), drive_noise, frames[k], net.graph);
    });
    std::size_t nodes = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      nodes += graphs[k][0].size();
      set.add(static_cast<std::uint32_t>(d), static_cast<std::uint32_t>(frames[k]), drive.poses[frames[k]].block<3, 1>(0, 3),
              std::move(graphs[k]));
    }
    std::fprintf(stderr, "sim-%s (world %llu): %zu frames, %.1f nodes a graph\n", drives[d].c_str(),
                 static_cast<unsigned long long>(a.d.sim_seed), frames.size(),
                 frames.empty() ? 0.0 : static_cast<double>(nodes) / static_cast<double>(frames.size()));
  }

  // Validation: the protocol pairs of the validation drive, graphs (exact and noisy) made once.
  const auto vsrc = a.d.open(a.d.val, a.d.val_seed);
  dsc::eval::GroundTruthConfig gt;
  const auto vpairs = dsc::train::protocol_validation_pairs(vsrc.source->trajectory(), gt, a.d.val_stride);
  const auto vframes = dsc::eval::frames_of(vpairs);
  std::vector<std::vector<std::vector<sg::Node>>> vgraphs(vframes.size());
  dsc::eval::PerturbConfig val_noise = noise;  // the evaluation's noisy-label draw (seed 0)
  dsc::eval::parallel_for(vframes.size(), a.threads, [&](std::size_t k) {
    vgraphs[k] = versions(vsrc.source->frame(vframes[k]), val_noise, vframes[k], net.graph);
  });
  std::map<std::uint32_t, std::size_t> slot;
  for (std::size_t k = 0; k < vframes.size(); ++k) slot[vframes[k]] = k;
  std::size_t positives = 0;
  for (const auto& p : vpairs) positives += p.label;
  std::fprintf(stderr, "validation %s (world %llu): %zu frames, %zu pairs (%zu positive)\n", a.d.val.c_str(),
               static_cast<unsigned long long>(a.d.val_seed), vframes.size(), vpairs.size(), positives);
  // The selection score: F1max on the validation pairs, the mean over the label versions.
  std::string detail;
  auto validate = [&](const sg::SgprMethod& m) {
    const std::size_t nv = vgraphs.empty() ? 0 : vgraphs[0].size();
    double sum = 0;
    detail.clear();
    for (std::size_t v = 0; v < nv; ++v) {
      std::vector<Eigen::VectorXf> e(vframes.size());
      dsc::eval::parallel_for(vframes.size(), a.threads, [&](std::size_t k) { e[k] = m.embed(vgraphs[k][v]); });
      std::vector<double> scores;
      std::vector<int> labels;
      for (const auto& p : vpairs) {
        const auto& x = e[slot.at(p.query)];
        const auto& y = e[slot.at(p.database)];
        scores.push_back(0.5 * (m.pair_score(x, y) + m.pair_score(y, x)));
        labels.push_back(p.label);
      }
      const double f1 = dsc::eval::pair_metrics(scores, labels).f1_max;
      char buf[48];
      std::snprintf(buf, sizeof buf, "%s%.4f", v ? "," : "", f1);
      detail += buf;
      sum += f1;
    }
    return nv ? sum / static_cast<double>(nv) : 0.0;
  };

  dsc::cli::CheckpointLog log(a.out, "val_score,val_f1max_exact,val_f1max_noisy", "validation");
  return log.finish(sg::train_sgpr(a.cfg, set, validate, [&](const sg::SgprCheckpoint& c) { log.add(c, detail); }));
}

}  // namespace

DSC_COMMAND("train-sgpr", "Train SGPR's graph similarity network on simulated drives (models/sgpr.md)", [](CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->d.add_options(sub);
  sub.add_option("--label-noise", a->label_noise, "each frame also with noisy labels: this fraction of points a random other class")
      ->capture_default_str();
  sub.add_option("--label-confusion", a->label_confusion, "... and this fraction of a confusable class's points its partner")
      ->capture_default_str();
  sub.add_option("--threads", a->threads, "threads making the graphs (training itself: one)")->capture_default_str();
  sub.add_option("--batch", a->cfg.batch, "pairs per step, half positive (each scored in both orders)")->capture_default_str();
  sub.add_option("--lr", a->cfg.lr, "Adam learning rate")->capture_default_str();
  sub.add_option("--weight-decay", a->cfg.weight_decay, "Adam weight decay")->capture_default_str();
  sub.add_option("--steps-per-checkpoint", a->cfg.steps_per_checkpoint, "steps between validations")->capture_default_str();
  sub.add_option("--max-checkpoints", a->cfg.max_checkpoints, "at most this many")->capture_default_str();
  sub.add_option("--time-budget", a->cfg.time_budget_s, "seconds of training (validation excluded)")->capture_default_str();
  sub.add_option("--seed", a->cfg.seed, "weights and batches")->capture_default_str();
  sub.add_option("--out", a->out, "output folder: best.dscm, train_log.csv")->capture_default_str();
  return [a] { return run(*a); };
});
