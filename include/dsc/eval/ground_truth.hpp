#pragma once
// Ground truth of the place-recognition protocol (docs/evaluation.md):
//   positive  : camera x-z distance < positive_distance_m (3 m) and index gap > min_index_gap (50)
//   negative  : camera x-z distance > negative_distance_m (20 m)
//   time rule : pairs whose times differ by <= min_time_gap_s (30 s) are dropped (the DSC paper's
//               addition to SSC's lists); TimeRule says whether it drops negatives too.
// Pairs read from SSC's lists (`query database label`, the query index is the larger) and pairs
// generated with SSC's gen_pairs rule look the same.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/trajectory.hpp"

namespace dsc::eval {

struct Pair {
  std::uint32_t query = 0;     // the later frame (SSC: larger index)
  std::uint32_t database = 0;  // the earlier frame
  int label = 0;               // 1 positive (same place), 0 negative

  bool operator==(const Pair& o) const {
    return query == o.query && database == o.database && label == o.label;
  }
};

enum class TimeRule {
  None,           // keep every pair (SSC's own evaluation)
  PositivesOnly,  // drop positives <= min_time_gap_s apart, keep all negatives
  All,            // drop every pair <= min_time_gap_s apart (default: the paper's literal wording)
};
const char* to_string(TimeRule rule);               // "none" | "positives" | "all"
TimeRule time_rule_from_string(const std::string& s);  // throws dsc::Error on anything else

struct GroundTruthConfig {
  double positive_distance_m = 3.0;   // positive: distance strictly below (paper, SSC)
  double negative_distance_m = 20.0;  // negative: distance strictly above (paper, SSC)
  int min_index_gap = 50;             // positive: query - database > this (SSC gen_pairs)
  double min_time_gap_s = 30.0;       // time rule: |t_q - t_d| <= this is dropped (paper)
  TimeRule time_rule = TimeRule::All;
  int negatives_per_positive = 100;   // SSC's neg_100: 100 x (number of positives) negatives
  std::uint64_t seed = 0;             // negative sampling of generate_pairs
};

struct PairCounts {
  std::size_t positives = 0;
  std::size_t negatives = 0;
  std::size_t total() const { return positives + negatives; }
};
PairCounts count_pairs(const std::vector<Pair>& pairs);

// Camera x-z distance of frames i and j (Trajectory::ground_xz).
double ground_distance(const Trajectory& trajectory, std::size_t i, std::size_t j);

// SSC pair list: one `query database label` a line (indices may be zero-padded). Throws
// dsc::Error naming the file and line on malformed input.
std::vector<Pair> read_pairs(const std::filesystem::path& path);
void write_pairs(const std::filesystem::path& path, const std::vector<Pair>& pairs);  // atomic

// SSC's gen_pairs over `frames` (ascending frame indices; empty = every frame): every positive
// (query > database + min_index_gap, distance < positive_distance_m), then
// negatives_per_positive x positives negatives drawn uniformly without replacement (seeded;
// Knuth's selection sampling over the pairs query > database with distance >
// negative_distance_m, in row-major order) — all negatives when there are fewer. The time rule
// is NOT applied here: call apply_time_rule, as for the lists read from disk.
// gap_index: where frame i of the trajectory is a sparse subset, the original index of frame i
// (the index gap rule uses it); empty = the frame index itself.
std::vector<Pair> generate_pairs(const Trajectory& trajectory, const GroundTruthConfig& config,
                                 const std::vector<std::uint32_t>& frames = {},
                                 const std::vector<std::size_t>& gap_index = {});

// Drops pairs by the time rule of `config`. Throws dsc::Error when the rule needs times and the
// trajectory has none, or when a pair index is out of range.
struct TimeRuleStats {
  std::size_t positives_dropped = 0;
  std::size_t negatives_dropped = 0;
};
std::vector<Pair> apply_time_rule(const std::vector<Pair>& pairs, const Trajectory& trajectory,
                                  const GroundTruthConfig& config, TimeRuleStats* stats = nullptr);

// Keeps the pairs whose two frames are both in `frames` (ascending), for subsampled quick runs.
std::vector<Pair> restrict_pairs(const std::vector<Pair>& pairs,
                                 const std::vector<std::uint32_t>& frames);

// Frames referenced by the pairs, ascending, unique.
std::vector<std::uint32_t> frames_of(const std::vector<Pair>& pairs);

}  // namespace dsc::eval
