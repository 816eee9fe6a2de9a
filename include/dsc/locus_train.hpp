#pragma once
// Training Locus's segment network (LibTorch inside, a torch-free API; models/locus.md).
//
// Data: the segments of simulated drives. Two segments are the same object when they come from
// frames at most `max_frame_gap` apart, their centroids in the world (the frames' poses) lie
// within `match_radius`, each is the other's nearest, and their voxel counts differ by at most
// a factor `max_size_ratio`. Loss: InfoNCE over a batch of such pairs from distinct objects
// (objects joined through chains of pairs), both directions, temperature `temperature`.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/best_checkpoint.hpp"
#include "dsc/locus.hpp"

namespace dsc::locus {

// The segments of a set of frames, in frame order.
struct SegmentSet {
  int cells = 0;                                 // grid values per segment
  std::vector<std::uint8_t> grids;               // segments x cells, 0/1
  std::vector<std::array<float, 3>> extents;
  std::vector<std::uint32_t> frame;              // a segment's frame (an index the caller chose)
  std::vector<Eigen::Vector3f> world_centroid;   // its centroid in the world
  std::vector<std::uint32_t> voxels;             // its voxel count
  std::size_t size() const { return frame.size(); }
  // Appends one frame's segments (centroids moved to the world by lidar_to_world).
  void add_frame(std::uint32_t frame_index, const std::vector<Segment>& segments, const Eigen::Matrix4d& lidar_to_world,
                 const LocusConfig& config);
  SegmentInput input(std::size_t i) const;
};

struct PairConfig {
  int max_frame_gap = 10;     // in frame indices of SegmentSet::frame
  double match_radius = 0.5;  // m
  double max_size_ratio = 2.0;
};
// Pairs (i, j), i < j, of the same object by the rule above, in order.
std::vector<std::pair<std::uint32_t, std::uint32_t>> same_object_pairs(const SegmentSet& set, const PairConfig& config = {});

struct LocusTrainConfig {
  LocusConfig network;
  int batch = 128;              // pairs per step
  double lr = 1e-3;             // Adam
  double temperature = 0.1;
  int steps_per_checkpoint = 300;
  int max_checkpoints = 20;
  double time_budget_s = 2700;  // no checkpoint round starts that would end past it (by the last round's time)
  std::uint64_t seed = 7;       // initial weights and batches
};

using LocusCheckpoint = train::ScoredCheckpoint;
using LocusTrainResult = train::BestCheckpoint<LocusMethod>;

// Trains on one thread. `validate` scores a model (higher is better); `on_checkpoint` is told
// of each checkpoint (e.g. to print it). Throws dsc::Error when there are fewer pairs of
// distinct objects than one batch.
LocusTrainResult train_locus(const LocusTrainConfig& config, const SegmentSet& segments,
                             const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
                             const std::function<double(const LocusMethod&)>& validate,
                             const std::function<void(const LocusCheckpoint&)>& on_checkpoint = {});

// The LibTorch network's forward of one input with `method`'s weights (for tests: the plain
// forward must give the same features).
std::vector<float> torch_segment_feature(const LocusMethod& method, const SegmentInput& input);

}  // namespace dsc::locus
