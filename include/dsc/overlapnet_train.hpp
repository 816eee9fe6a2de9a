#pragma once
// Training OverlapNet (LibTorch inside, a torch-free API; models/overlapnet.md).
//
// Data: the range images of frames of simulated drives with their sensor poses. A pair is two
// frames of one drive: with probability near_fraction a frame whose position lies within
// near_distance of the anchor (a revisit, more than revisit_gap frames away, with probability
// revisit_fraction where the anchor has one), else any frame of the drive. Its targets are
// computed from the poses and scans as OverlapNet does: the ground-truth overlap
// (ground_truth_overlap) and the relative yaw. Each image of a pair is turned by a random multiple
// of the leg's column stride (its columns rolled, its normals turned with it). The loss: binary
// cross-entropy of the delta head against the overlap, plus yaw_weight times the cross-entropy of
// the correlation over the shifts against the yaw's shift, for pairs overlapping by yaw_min_overlap.
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Geometry>

#include "dsc/best_checkpoint.hpp"
#include "dsc/overlapnet.hpp"

namespace dsc::overlapnet {

struct ScanSet {
  std::vector<RangeImage> images;
  std::vector<Eigen::Isometry3d> pose;  // per frame: the sensor's pose in the drive's world
  std::vector<std::uint32_t> drive;
  std::vector<std::uint32_t> index;     // per frame: its frame index in the drive
  void add(std::uint32_t drive_id, std::uint32_t frame_index, const Eigen::Isometry3d& sensor_pose, RangeImage image);
  std::size_t size() const { return images.size(); }
};

struct OverlapNetTrainConfig {
  OverlapNetConfig network;
  int batch = 16;                  // pairs per step
  double lr = 1e-3;                // Adam
  double near_fraction = 0.6;
  double near_distance = 15.0;     // m
  double revisit_fraction = 0.5;
  int revisit_gap = 300;
  double yaw_weight = 0.1;
  double yaw_min_overlap = 0.3;
  int steps_per_checkpoint = 500;
  int max_checkpoints = 20;        // 10 000 steps: a fixed count, so that the machine's load cannot change the model
  double time_budget_s = 3600;     // a cap: no checkpoint round starts that would end past it (by the last round's time)
  int threads = 2;                 // LibTorch intra-op threads
  std::uint64_t seed = 7;          // initial weights, pairs and turns
  void validate() const;           // throws dsc::Error (BadInput) naming the bad field
};

using OverlapNetCheckpoint = train::ScoredCheckpoint;
using OverlapNetTrainResult = train::BestCheckpoint<OverlapNetMethod>;

// The network input of `image` turned by `columns` columns (a multiple of nothing in particular):
// every channel's columns rolled right by `columns`, the normal turned by -2 pi columns / cols
// about z, as the same scan seen by a sensor turned that far (relative_yaw's sign).
std::vector<float> turned_input(const RangeImage& image, const RangeConfig& config, int columns);

OverlapNetTrainResult train_overlapnet(const OverlapNetTrainConfig& config, const ScanSet& scans,
                                       const std::function<double(const OverlapNetMethod&)>& validate,
                                       const std::function<void(const OverlapNetCheckpoint&)>& on_checkpoint = {});

// The LibTorch network (the method's weights) on two network inputs: {overlap, correlation...};
// for tests, the plain forward must agree.
std::vector<double> torch_forward(const OverlapNetMethod& method, const std::vector<float>& input_a,
                                  const std::vector<float>& input_b);

}  // namespace dsc::overlapnet
