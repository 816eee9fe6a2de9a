#pragma once
// The pair lists of the evaluation over the sources of dsc_sources (dsc/sources.hpp: KITTI
// folders, recordings, the simulator, concatenation), whose names are also brought in here.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dsc/eval/ground_truth.hpp"
#include "dsc/frame_source.hpp"
#include "dsc/sources.hpp"

namespace dsc::eval {

using sources::builtin_data;
using sources::concat_sources;
using sources::ConcatSource;
using sources::default_shared_data;
using sources::open_kitti;
using sources::open_simulated;
using sources::OpenedSource;
using sources::SimSourceOptions;

// Pairs over original frame indices -> local indices of a sparse source; pairs naming an
// absent frame are dropped. Identity when original_index is empty.
std::vector<Pair> to_local_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index);

// The pair list of one source, as `dsc eval --pairs` builds it.
struct PairSpec {
  // "neg_K": SSC's list ROOT/neg_K/<id>.txt, id = sequence_id or else the source's label; where
  // that file is missing (neg_100 of 00 and 05) it is generated with SSC's rule and K negatives
  // per positive, and PairSetInfo::notice says so where the id is not a KITTI sequence number.
  // "generated": always generate (K = gt.negatives_per_positive).
  std::string kind = "neg_100";
  std::filesystem::path root;   // folder holding neg_K/NN.txt
  std::string sequence_id;      // the SSC list to use ("07" for a folder named sim07); "": the label
  std::filesystem::path file;   // an explicit pair file (SSC format, frame numbers): replaces `kind`
  GroundTruthConfig gt;         // distances, index gap, time rule, seed of the generator
  std::size_t stride = 1;       // quick runs: only frames i % stride == 0 (local indices)
  std::size_t max_frames = 0;   // quick runs: only frames i < max_frames (0: all)
};

struct PairSetInfo {
  std::string origin;           // "SSC list <file>" or "generated (K negatives/positive, seed S)"
  std::string notice;           // a choice the caller did not ask for, to be shown loudly ("" if none)
  PairCounts before;            // before the time rule (after subsampling)
  PairCounts after;
  TimeRuleStats dropped;
};

// Reads or generates the pairs, maps them to local indices, subsamples, applies the time rule.
std::vector<Pair> build_pairs(const OpenedSource& source, const PairSpec& spec, PairSetInfo* info = nullptr);

// Pairs of local frame indices back to the source's frame numbers (original_index; identity
// where it is empty), so that a pair file of a sparse folder names the scans it holds.
std::vector<Pair> to_original_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index);

// Local frames kept by stride / max_frames.
std::vector<std::uint32_t> subsample_frames(std::size_t size, std::size_t stride, std::size_t max_frames);

}  // namespace dsc::eval
