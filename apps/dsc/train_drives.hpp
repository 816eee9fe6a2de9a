#pragma once
// The simulated drives `dsc train-locus` and `dsc train-sgpr` train and validate on, and their
// options.
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsc/eval/sources.hpp"

namespace dsc::cli {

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

}  // namespace dsc::cli
