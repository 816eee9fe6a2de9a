// `dsc pairs`: an SSC-style pair list (`query database label` a line) from the ground truth of a
// recording: positives closer than --positive-distance (and more than --min-index-gap frames
// apart), --negatives K negatives per positive farther than --negative-distance, drawn with
// --seed, then the time rule. The list is what `dsc eval` reads as its pairs.
//
//   dsc pairs --input drive.bag --poses gt.txt --poses-format tum --out pairs.txt
#include <cmath>
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/sources.hpp"

namespace {

namespace ev = dsc::eval;

struct PairsArgs {
  dsc::cli::InputArgs input;
  std::string out;
  ev::GroundTruthConfig gt;
  std::string time_rule = "all";
};

// A distance or a gap: finite and not negative (NaN would make every comparison false).
void require_non_negative(const char* option, double v) {
  if (!(std::isfinite(v) && v >= 0)) throw dsc::Error(std::string(option) + " must be a finite number >= 0, not " + std::to_string(v));
}

int run_pairs(const PairsArgs& a) {
  require_non_negative("--positive-distance", a.gt.positive_distance_m);
  require_non_negative("--negative-distance", a.gt.negative_distance_m);
  require_non_negative("--min-time-gap", a.gt.min_time_gap_s);
  if (a.gt.min_index_gap < 0) throw dsc::Error("--min-index-gap must be >= 0 frames, not " + std::to_string(a.gt.min_index_gap));
  if (a.gt.negatives_per_positive < 0) throw dsc::Error("--negatives must be >= 0, not " + std::to_string(a.gt.negatives_per_positive));
  const ev::OpenedSource s = dsc::cli::open_inputs(a.input).front();
  ev::PairSpec spec;
  spec.kind = "generated";
  spec.gt = a.gt;
  spec.gt.time_rule = ev::time_rule_from_string(a.time_rule);
  ev::PairSetInfo info;
  const auto pairs = ev::build_pairs(s, spec, &info);
  ev::write_pairs(a.out, pairs);
  std::printf("%s: %zu frames; %s: %zu positives, %zu negatives; time rule dropped %zu positives, %zu negatives -> "
              "%zu positives, %zu negatives -> %s\n",
              s.label.c_str(), s.source->size(), info.origin.c_str(), info.before.positives, info.before.negatives,
              info.dropped.positives_dropped, info.dropped.negatives_dropped, info.after.positives, info.after.negatives,
              a.out.c_str());
  return 0;
}

}  // namespace

DSC_COMMAND("pairs", "Pair list (query database label) from the ground truth of a recording", [](CLI::App& sub) {
  auto a = std::make_shared<PairsArgs>();
  dsc::cli::add_input_options(sub, a->input);
  sub.get_option("--input")->required();
  sub.add_option("--out", a->out, "pair list to write (atomically)")->required();
  sub.add_option("--positive-distance", a->gt.positive_distance_m, "metres: positives are closer")->capture_default_str();
  sub.add_option("--negative-distance", a->gt.negative_distance_m, "metres: negatives are farther")->capture_default_str();
  sub.add_option("--min-index-gap", a->gt.min_index_gap, "frames: positives are further apart")->capture_default_str();
  sub.add_option("--min-time-gap", a->gt.min_time_gap_s, "seconds of the time rule")->capture_default_str();
  sub.add_option("--time-rule", a->time_rule, "all | positives | none: which pairs <= --min-time-gap apart are dropped")
      ->capture_default_str();
  sub.add_option("--negatives", a->gt.negatives_per_positive, "negatives per positive")->capture_default_str();
  sub.add_option("--seed", a->gt.seed, "seed of the negative sampling")->capture_default_str();
  return [a] { return run_pairs(*a); };
});
