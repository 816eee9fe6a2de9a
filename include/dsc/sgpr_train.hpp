#pragma once
// Training SGPR's graph similarity network (LibTorch inside, a torch-free API; models/sgpr.md).
//
// Data: the semantic graphs of frames of simulated drives, each frame possibly in several
// versions (exact and noisy labels). A pair is positive when the two frames' positions lie within
// positive_distance, negative beyond negative_distance (SGPR's 3 m / 20 m); pairs in between are
// never drawn, nor pairs across drives. A batch holds `batch` pairs, half positive, each scored
// in both orders (as SGPR trains), with binary cross-entropy. Each graph is turned by a random yaw
// and its centroids jittered. The network's batch norms are folded into the exported weights.
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "dsc/best_checkpoint.hpp"
#include "dsc/sgpr.hpp"

namespace dsc::sgpr {

struct GraphSet {
  std::vector<std::vector<std::vector<Node>>> graphs;  // per frame: its versions (at least one)
  std::vector<Eigen::Vector3d> position;               // per frame: the sensor's position (m)
  std::vector<std::uint32_t> drive;                    // per frame: its drive
  std::vector<std::uint32_t> index;                    // per frame: its frame index in the drive
  void add(std::uint32_t drive_id, std::uint32_t frame_index, const Eigen::Vector3d& position,
           std::vector<std::vector<Node>> versions);
  std::size_t size() const { return position.size(); }
};

struct SgprTrainConfig {
  SgprConfig network;
  int batch = 16;                  // pairs per step (each in both orders)
  double lr = 1e-3;                // Adam
  double weight_decay = 5e-4;      // Adam's L2 term, as SGPR
  double positive_distance = 3.0;  // m
  double negative_distance = 20.0; // m
  // A positive is drawn from frames more than revisit_gap frames apart with this probability
  // (where the frame has such a positive), else from any positive.
  double revisit_fraction = 0.5;
  int revisit_gap = 300;
  double jitter = 0.01;            // m, Gaussian, clipped at 5 sigma
  int steps_per_checkpoint = 200;
  int max_checkpoints = 100;
  double time_budget_s = 3600;     // no checkpoint round starts that would end past it (by the last round's time)
  std::uint64_t seed = 7;          // initial weights and batches
};

using SgprCheckpoint = train::ScoredCheckpoint;
using SgprTrainResult = train::BestCheckpoint<SgprMethod>;

// Trains on one thread. Throws dsc::Error when no frame has both a positive and a negative.
SgprTrainResult train_sgpr(const SgprTrainConfig& config, const GraphSet& graphs,
                           const std::function<double(const SgprMethod&)>& validate,
                           const std::function<void(const SgprCheckpoint&)>& on_checkpoint = {});

// The LibTorch network (with the method's folded weights) on two graphs, this order: for tests,
// the plain forward's pair_score(embed(a), embed(b)) must agree.
double torch_pair_score(const SgprMethod& method, const std::vector<Node>& a, const std::vector<Node>& b);

}  // namespace dsc::sgpr
