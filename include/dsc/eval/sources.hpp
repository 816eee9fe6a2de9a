#pragma once
// Frame sources as the evaluation opens them: a KITTI-layout folder (real or simulated scans on
// disk), the on-the-fly simulator along a real KITTI trajectory, and the concatenation of
// several sources into one (for real-data sanity checks across sequences).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dsc/eval/ground_truth.hpp"
#include "dsc/frame_source.hpp"

namespace dsc::eval {

// The real-data folder: $DSC_SHARED_DATA, else <source tree>/../shared/data.
// Default --pairs-root is <it>/kitti/ssc_pairs, default --sim-root <it>/kitti/sequences.
std::filesystem::path default_shared_data();
// The source tree's data/: the built-in trajectories (demo, val-city) that ship with dsc.
std::filesystem::path builtin_data();

struct OpenedSource {
  std::shared_ptr<const FrameSource> source;
  std::string id;     // descriptor-cache name (kind, label and a hash of what identifies the data)
  std::string label;  // "00": the table column and the pair-list name
  // Original frame index of local frame i where the source is a sparse subset (KITTI folders
  // holding only some scans); empty = identity.
  std::vector<std::size_t> original_index;
};

// KITTI layout DIR (or DIR/velodyne). Label: the folder name ("00"). allow_sparse: accept a
// folder holding only some of the scans (see io::KittiSequenceOptions).
OpenedSource open_kitti(const std::filesystem::path& dir, bool allow_sparse = false);

// The simulator along the real trajectory SIM_ROOT/NN (poses.txt, times.txt, calib.txt; a folder
// without calib.txt, like the shared data's 03, is simulated with KITTI 00's Tr, sim::kitti_tr(),
// and its id carries "kittiTr"). A sequence missing from SIM_ROOT is taken from builtin_data()
// when it is there (`val-city`, `demo`: no --sim-root needed); the id does not name the folder.
// Throws dsc::Error when the simulator is not built or the trajectory is in neither.
struct SimSourceOptions {
  std::filesystem::path root;       // folder holding NN/poses.txt ... (the real KITTI ground truth)
  std::uint64_t seed = 0;           // world + sensor noise seed
  std::string sensor = "hdl64e";    // sim::SensorConfig::preset name
  // "kitti": the world of sim::kitti_world_profile(NN) (difficulty calibrated per sequence; the
  // defaults where NN has no profile); "none": sim::WorldConfig{} for every sequence; "random":
  // sim::randomized_world_profile(seed, NN) (domain randomisation for training worlds).
  std::string world_profile = "kitti";
};
OpenedSource open_simulated(const std::string& sequence, const SimSourceOptions& options);

// Several sources end to end as one: local frame indices run on, poses of part k are shifted by
// k * offset_m along camera x and times by the preceding parts' span + offset_s, so every pair
// across parts is a negative (> 20 m, > 30 s apart) and never a positive.
class ConcatSource : public FrameSource {
 public:
  ConcatSource(std::vector<std::shared_ptr<const FrameSource>> parts, std::string name,
               double offset_m = 1e5, double offset_s = 1e4);
  std::string name() const override { return name_; }
  std::size_t size() const override { return trajectory_.size(); }
  PointCloud frame(std::size_t i) const override;
  const Trajectory& trajectory() const override { return trajectory_; }
  std::size_t part_of(std::size_t i) const;  // which part frame i comes from
  std::size_t start_of(std::size_t part) const { return starts_.at(part); }

 private:
  std::vector<std::shared_ptr<const FrameSource>> parts_;
  std::vector<std::size_t> starts_;
  std::string name_;
  Trajectory trajectory_;
};
OpenedSource concat_sources(const std::vector<OpenedSource>& parts);

// Pairs over original frame indices -> local indices of a sparse source; pairs naming an
// absent frame are dropped. Identity when original_index is empty.
std::vector<Pair> to_local_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index);

// The pair list of one source, as `dsc eval --pairs` builds it.
struct PairSpec {
  // "neg_K": SSC's list ROOT/neg_K/<label>.txt; where that file is missing (neg_100 of 00 and 05,
  // or any simulated/concatenated source without a list) it is generated with SSC's rule and
  // K negatives per positive. "generated": always generate (K = gt.negatives_per_positive).
  std::string kind = "neg_100";
  std::filesystem::path root;   // folder holding neg_K/NN.txt
  GroundTruthConfig gt;         // distances, index gap, time rule, seed of the generator
  std::size_t stride = 1;       // quick runs: only frames i % stride == 0 (local indices)
  std::size_t max_frames = 0;   // quick runs: only frames i < max_frames (0: all)
};

struct PairSetInfo {
  std::string origin;           // "SSC list <file>" or "generated (K negatives/positive, seed S)"
  PairCounts before;            // before the time rule (after subsampling)
  PairCounts after;
  TimeRuleStats dropped;
};

// Reads or generates the pairs, maps them to local indices, subsamples, applies the time rule.
std::vector<Pair> build_pairs(const OpenedSource& source, const PairSpec& spec, PairSetInfo* info = nullptr);

// Local frames kept by stride / max_frames.
std::vector<std::uint32_t> subsample_frames(std::size_t size, std::size_t stride, std::size_t max_frames);

}  // namespace dsc::eval
