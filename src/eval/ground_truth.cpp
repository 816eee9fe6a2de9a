#include "dsc/eval/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "random.hpp"
#include "text_lines.hpp"

namespace dsc::eval {

const char* to_string(TimeRule rule) {
  switch (rule) {
    case TimeRule::None: return "none";
    case TimeRule::PositivesOnly: return "positives";
    case TimeRule::All: return "all";
  }
  return "?";
}

TimeRule time_rule_from_string(const std::string& s) {
  if (s == "none") return TimeRule::None;
  if (s == "positives") return TimeRule::PositivesOnly;
  if (s == "all") return TimeRule::All;
  throw Error("time rule must be none, positives or all, not '" + s + "'");
}

PairCounts count_pairs(const std::vector<Pair>& pairs) {
  PairCounts c;
  for (const auto& p : pairs) (p.label == 1 ? c.positives : c.negatives)++;
  return c;
}

double ground_distance(const Trajectory& trajectory, std::size_t i, std::size_t j) {
  return (trajectory.ground_xz(i) - trajectory.ground_xz(j)).norm();
}

std::vector<Pair> read_pairs(const std::filesystem::path& path) {
  std::vector<Pair> pairs;
  detail::for_each_line(path, "'query database label' (label 0 or 1)", [&](std::istringstream& ls) {
    long long q = -1, d = -1, label = -1;
    std::string extra;
    if (!(ls >> q >> d >> label) || (ls >> extra) || q < 0 || d < 0 || q > 0xffffffffLL || d > 0xffffffffLL ||
        (label != 0 && label != 1))
      return false;
    pairs.push_back({static_cast<std::uint32_t>(q), static_cast<std::uint32_t>(d), static_cast<int>(label)});
    return true;
  });
  return pairs;
}

void write_pairs(const std::filesystem::path& path, const std::vector<Pair>& pairs) {
  std::string out;
  out.reserve(pairs.size() * 16);
  char buf[64];
  for (const auto& p : pairs) {
    std::snprintf(buf, sizeof buf, "%06u %06u %d\n", p.query, p.database, p.label);
    out += buf;
  }
  write_file_atomic(path, out);
}

std::vector<Pair> generate_pairs(const Trajectory& trajectory, const GroundTruthConfig& config,
                                 const std::vector<std::uint32_t>& frames_in,
                                 const std::vector<std::size_t>& gap_index) {
  if (!gap_index.empty() && gap_index.size() != trajectory.size())
    throw Error("generate_pairs: gap_index has " + std::to_string(gap_index.size()) + " entries for " +
                std::to_string(trajectory.size()) + " poses", Error::Kind::Internal);
  auto gap_of = [&](std::uint32_t f) {
    return static_cast<long long>(gap_index.empty() ? f : gap_index[f]);
  };
  std::vector<std::uint32_t> frames = frames_in;
  if (frames.empty()) {
    frames.resize(trajectory.size());
    std::iota(frames.begin(), frames.end(), 0u);
  }
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (frames[k] >= trajectory.size() || (k > 0 && frames[k] <= frames[k - 1]))
      throw Error("generate_pairs: frames must ascend and lie below the trajectory size " +
                  std::to_string(trajectory.size()));
  }
  if (config.negatives_per_positive < 0) throw Error("negatives_per_positive must be >= 0");
  if (config.min_index_gap < 0) throw Error("min_index_gap must be >= 0");
  // NaN fails every comparison: it would silently give no positives (or no time rule).
  if (!(config.positive_distance_m >= 0 && config.negative_distance_m >= 0 && config.min_time_gap_s >= 0))
    throw Error("positive_distance_m, negative_distance_m and min_time_gap_s must be numbers >= 0");
  std::vector<Eigen::Vector2d> xz(frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) xz[k] = trajectory.ground_xz(frames[k]);

  std::vector<Pair> pairs;
  std::size_t negatives_total = 0;
  for (std::size_t a = 0; a < frames.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      const double dist = (xz[a] - xz[b]).norm();
      if (dist < config.positive_distance_m &&
          gap_of(frames[a]) - gap_of(frames[b]) > config.min_index_gap) {
        pairs.push_back({frames[a], frames[b], 1});
      } else if (dist > config.negative_distance_m) {
        ++negatives_total;
      }
    }
  }
  const std::size_t wanted = std::min<std::size_t>(
      negatives_total, pairs.size() * static_cast<std::size_t>(config.negatives_per_positive));
  // Knuth's Algorithm S: each negative kept with probability (still wanted) / (still left).
  SplitMix64 rng(config.seed);
  std::size_t left = negatives_total, need = wanted;
  const std::size_t first_negative = pairs.size();
  for (std::size_t a = 0; a < frames.size() && need > 0; ++a) {
    for (std::size_t b = 0; b < a && need > 0; ++b) {
      if ((xz[a] - xz[b]).norm() <= config.negative_distance_m) continue;
      if (static_cast<double>(left) * rng.uniform() < static_cast<double>(need)) {
        pairs.push_back({frames[a], frames[b], 0});
        --need;
      }
      --left;
    }
  }
  // SSC's lists are shuffled; shuffle the negatives (deterministically) as well.
  for (std::size_t k = pairs.size(); k > first_negative + 1; --k) {
    const std::size_t j = first_negative + rng.below(k - first_negative);
    std::swap(pairs[k - 1], pairs[j]);
  }
  return pairs;
}

std::vector<Pair> apply_time_rule(const std::vector<Pair>& pairs, const Trajectory& trajectory,
                                  const GroundTruthConfig& config, TimeRuleStats* stats) {
  TimeRuleStats s;
  if (config.time_rule == TimeRule::None) {
    if (stats) *stats = s;
    return pairs;
  }
  if (!trajectory.has_times())
    throw Error("the 30 s time rule needs times.txt (one time per pose); use time rule 'none'");
  std::vector<Pair> kept;
  kept.reserve(pairs.size());
  for (const auto& p : pairs) {
    if (p.query >= trajectory.size() || p.database >= trajectory.size())
      throw Error("pair " + std::to_string(p.query) + " " + std::to_string(p.database) +
                  " is out of range of a trajectory of " + std::to_string(trajectory.size()) + " poses");
    const bool close_in_time =
        std::abs(trajectory.times[p.query] - trajectory.times[p.database]) <= config.min_time_gap_s;
    const bool applies = p.label == 1 || config.time_rule == TimeRule::All;
    if (close_in_time && applies) {
      (p.label == 1 ? s.positives_dropped : s.negatives_dropped)++;
      continue;
    }
    kept.push_back(p);
  }
  if (stats) *stats = s;
  return kept;
}

std::vector<Pair> restrict_pairs(const std::vector<Pair>& pairs, const std::vector<std::uint32_t>& frames) {
  std::vector<Pair> kept;
  for (const auto& p : pairs) {
    if (std::binary_search(frames.begin(), frames.end(), p.query) &&
        std::binary_search(frames.begin(), frames.end(), p.database))
      kept.push_back(p);
  }
  return kept;
}

std::vector<std::uint32_t> frames_of(const std::vector<Pair>& pairs) {
  std::vector<std::uint32_t> f;
  f.reserve(pairs.size() * 2);
  for (const auto& p : pairs) {
    f.push_back(p.query);
    f.push_back(p.database);
  }
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end()), f.end());
  return f;
}

}  // namespace dsc::eval
