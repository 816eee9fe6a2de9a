#pragma once
// The simulated drives `dsc train-locus`, `dsc train-sgpr` and `dsc train-overlapnet` train and
// validate on, their options, and the log of their checkpoints.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/best_checkpoint.hpp"
#include "dsc/error.hpp"
#include "dsc/sources.hpp"
#include "dsc/eval/sources.hpp"

namespace dsc::cli {

// A training drive: its source, the sensor pose of every frame read, and the frames used.
struct TrainDrive {
  eval::OpenedSource src;
  std::vector<Eigen::Matrix4d> poses;
  std::vector<std::size_t> frames;  // every stride-th of the first max_frames (0: all)
};

struct TrainDrives {
  std::string train = "01,03,04,09,10";
  std::uint64_t sim_seed = 1;
  std::size_t stride = 2;
  std::size_t max_frames = 0;
  std::string val = "val-city";
  std::uint64_t val_seed = 2;
  int val_stride = 4;
  std::string sim_root;

  std::vector<std::string> drives() const {
    std::vector<std::string> out;
    std::stringstream ss(train);
    for (std::string item; std::getline(ss, item, ',');)
      if (!item.empty()) out.push_back(item);
    return out;
  }
  // Simulated drive `nn` in world `seed`.
  eval::OpenedSource open(const std::string& nn, std::uint64_t seed) const {
    SimArgs sim;
    sim.root = sim_root;
    sim.seed = seed;
    return eval::open_simulated(nn, sim_source_options(sim));
  }
  // Training drive `nn` (world sim_seed).
  TrainDrive training(const std::string& nn) const {
    TrainDrive d{open(nn, sim_seed), {}, {}};
    std::size_t n = d.src.source->size();
    if (max_frames) n = std::min(n, max_frames);
    auto poses = sources::rendered_lidar_poses(*d.src.source, n);
    if (!poses) throw Error(nn + ": not a simulated source");
    d.poses = std::move(*poses);
    for (std::size_t i = 0; i < n; i += stride) d.frames.push_back(i);
    return d;
  }
  void add_options(CLI::App& sub) {
    sub.add_option("--train", train, "simulated training drives")->capture_default_str();
    sub.add_option("--sim-seed", sim_seed, "world seed of the training drives")->capture_default_str();
    sub.add_option("--stride", stride, "use every N-th frame of a training drive")->capture_default_str();
    sub.add_option("--max-frames", max_frames, "only the first N frames of each drive (quick runs)");
    sub.add_option("--val", val, "validation drive")->capture_default_str();
    sub.add_option("--val-seed", val_seed, "world seed of the validation drive")->capture_default_str();
    sub.add_option("--val-stride", val_stride, "protocol pairs over every N-th validation frame")->capture_default_str();
    sub.add_option("--sim-root", sim_root, "folder of the real KITTI trajectories (default: the data folder)");
  }
};

// out/train_log.csv, rewritten at every checkpoint ("checkpoint,step,train_s,loss," + the score's
// columns), and a line on stderr for each.
class CheckpointLog {
 public:
  CheckpointLog(std::filesystem::path out, std::string score_columns = "val_f1max",
                std::string score_name = "validation F1max")
      : out_(std::move(out)), text_("checkpoint,step,train_s,loss," + score_columns + "\n"), name_(std::move(score_name)) {}

  // `detail`: more score columns (CSV, after the score) and, in brackets, on stderr.
  void add(const train::ScoredCheckpoint& c, const std::string& detail = "") {
    char line[200];
    std::snprintf(line, sizeof line, "%d,%d,%.1f,%.4f,%.4f%s%s\n", index_++, c.step, c.seconds, c.loss, c.validation,
                  detail.empty() ? "" : ",", detail.c_str());
    text_ += line;
    std::fprintf(stderr, "step %d: %.0f s, loss %.4f, %s %.4f%s%s%s\n", c.step, c.seconds, c.loss, name_.c_str(),
                 c.validation, detail.empty() ? "" : " (", detail.c_str(), detail.empty() ? "" : ")");
    write_file_atomic(out_ / "train_log.csv", text_);
  }

  // Saves the best checkpoint's model as out/best.dscm and says so on stdout.
  template <class Model>
  int finish(const train::BestCheckpoint<Model>& result) const {
    const auto path = out_ / "best.dscm";
    result.best_model.save(path);
    const auto& b = result.checkpoints[result.best];
    std::printf("best checkpoint: step %d (%s %.4f); wrote %s\n", b.step, name_.c_str(), b.validation,
                path.string().c_str());
    return 0;
  }

 private:
  std::filesystem::path out_;
  std::string text_, name_;
  int index_ = 0;
};

}  // namespace dsc::cli
