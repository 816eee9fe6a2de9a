// `dsc eval`: the paper's evaluation (Tables F1_EP, robust, time) on recordings with ground truth
// (KITTI folders, bags or folders of scans with --poses, MulRan, NCLT) or the simulator along real
// KITTI trajectories. All logic lives in dsc_eval (include/dsc/eval/*);
// this file parses options, prints tables and writes OUT/{tables.md, *.csv, scores/, plots/}.
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>

#include "cli.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/eval.hpp"
#include "dsc/eval/methods.hpp"
#include "dsc/eval/sources.hpp"

namespace {

namespace ev = dsc::eval;

struct EvalArgs {
  dsc::cli::InputArgs input;
  std::string sim;  // "00,02"
  dsc::cli::SimArgs simulator;
  bool concat = false;
  std::string methods = "sc";
  dsc::cli::ModelArgs network;
  std::string pairs = "neg_100";
  std::string pairs_root;
  std::vector<std::string> sequence_ids;  // the SSC list of each --sequence, in order
  std::string pairs_file;
  std::string time_rule = "all";
  double positive_distance = 3.0, negative_distance = 20.0, min_time_gap = 30.0;
  int min_index_gap = 50;
  bool rotate = false, occlude = false, skip_plain = false;
  double label_noise = 0.0, label_confusion = 0.0;
  std::string side = "both";
  std::uint64_t pair_seed = 0, perturb_seed = 0, timing_seed = 0;
  std::optional<std::uint64_t> legacy_seed;  // --seed: all three
  std::size_t stride = 1, max_frames = 0;
  bool recall = false, timing = false;
  int timing_queries = 10;
  std::string out = "eval-out";
  std::string cache;
  bool no_cache = false, no_plots = false;
  int threads = 2;
};

// The perturbed runs asked for, in table order, with their column prefixes: random yaw,
// occlusion, noisy labels (one run holding both label options).
std::vector<std::pair<ev::PerturbConfig, std::string>> perturbed_runs(const EvalArgs& a) {
  std::vector<std::pair<ev::PerturbConfig, std::string>> runs;
  ev::PerturbConfig p;
  p.seed = a.perturb_seed;
  if (a.rotate) {
    runs.emplace_back(p, "Rot");
    runs.back().first.rotate = true;
  }
  if (a.occlude) {
    runs.emplace_back(p, "Occ");
    runs.back().first.occlude = true;
  }
  if (a.label_noise > 0 || a.label_confusion > 0) {
    runs.emplace_back(p, "Lab");
    runs.back().first.label_noise = a.label_noise;
    runs.back().first.label_confusion = a.label_confusion;
  }
  return runs;
}

// One progress bar per phase, each finished before the next starts.
struct Bars {
  std::unique_ptr<dsc::cli::ProgressBar> bar;
  ev::ProgressFactory factory() {
    return [this](const std::string& phase) -> dsc::ProgressFn {
      if (bar) bar->finish();
      bar = std::make_unique<dsc::cli::ProgressBar>(phase);
      return bar->fn();
    };
  }
  void finish() {
    if (bar) bar->finish();
    bar.reset();
  }
};

std::string protocol_line(const EvalArgs& a, const std::vector<const ev::PairEvalResult*>& perturbed = {}) {
  std::ostringstream s;
  if (!a.pairs_file.empty()) s << "pairs: " << a.pairs_file;
  else if (a.pairs == "generated") s << "pairs: generated with SSC's rule (seed " << a.pair_seed << ")";
  else s << "pairs: " << a.pairs << " (SSC lists; missing lists generated with SSC's rule, seed " << a.pair_seed << ")";
  s << "; positive < " << a.positive_distance << " m and index gap > " << a.min_index_gap << ", negative > "
    << a.negative_distance << " m; time rule '" << a.time_rule << "': ";
  if (a.time_rule == "all") s << "every pair <= " << a.min_time_gap << " s apart dropped (positives AND negatives)";
  else if (a.time_rule == "positives") s << "positives <= " << a.min_time_gap << " s apart dropped, negatives kept";
  else s << "off";
  if (a.stride > 1 || a.max_frames) s << "; SUBSAMPLED: stride " << a.stride << ", max frames " << a.max_frames;
  for (std::size_t i = 0; i < perturbed.size(); ++i)
    s << (i ? ", " : "; perturbations (seeded per frame) ") << perturbed[i]->perturbation.tag();
  if (!perturbed.empty()) s << " on " << (a.side == "both" ? "both frames" : "the query frame") << " of each pair";
  return s.str();
}

int run_eval(EvalArgs a) {
  if (a.legacy_seed) a.pair_seed = a.perturb_seed = a.timing_seed = *a.legacy_seed;
  if (!a.sequence_ids.empty() && (a.sequence_ids.size() != a.input.paths.size() || a.concat))
    throw dsc::Error("--sequence-id: give one per --input (" + std::to_string(a.input.paths.size()) +
                     "), without --concat");
  if (a.recall && a.stride > 1)
    throw dsc::Error("--recall needs every frame (no --stride; --max-frames is fine): its exclusion window counts frames");
  for (const double f : {a.label_noise, a.label_confusion})
    if (!(f >= 0.0 && f <= 1.0)) throw dsc::Error("--label-noise and --label-confusion are fractions in [0, 1]");
  const auto shared = ev::default_shared_data();
  std::vector<ev::OpenedSource> sources;
  for (auto& s : dsc::cli::open_inputs(a.input)) sources.push_back(std::move(s));
  if (!a.sim.empty()) {
    const ev::SimSourceOptions so = dsc::cli::sim_source_options(a.simulator);
    std::stringstream ss(a.sim);
    std::string nn;
    while (std::getline(ss, nn, ','))
      if (!nn.empty()) {
        std::fprintf(stderr, "building the simulated world along %s ...\n", nn.c_str());
        sources.push_back(ev::open_simulated(nn, so));
      }
  }
  if (sources.empty()) throw dsc::Error("nothing to evaluate: give --input PATH and/or --sim NN[,NN...]");
  if (a.concat && sources.size() > 1) sources = {ev::concat_sources(sources)};

  const ev::MethodOptions mo = dsc::cli::method_options(a.network);
  std::vector<ev::MethodEntry> methods;
  for (const auto& name : ev::parse_method_list(a.methods)) {
    methods.push_back(ev::make_method_entry(name, mo));
    std::printf("method %-5s %s (cache fingerprint %s)\n", name.c_str(), ev::method_origin(name, mo).c_str(),
                methods.back().fingerprint.c_str());
    std::fflush(stdout);
  }

  ev::PairSpec spec;
  spec.kind = a.pairs;
  spec.root = a.pairs_root.empty() ? shared / "kitti" / "ssc_pairs" : std::filesystem::path(a.pairs_root);
  spec.gt.positive_distance_m = a.positive_distance;
  spec.gt.negative_distance_m = a.negative_distance;
  spec.gt.min_index_gap = a.min_index_gap;
  spec.gt.min_time_gap_s = a.min_time_gap;
  spec.gt.time_rule = ev::time_rule_from_string(a.time_rule);
  spec.gt.seed = a.pair_seed;
  spec.file = a.pairs_file;
  if (!a.pairs_file.empty() && sources.size() != 1)
    throw dsc::Error("--pairs-file names the pairs of one sequence; " + std::to_string(sources.size()) +
                     " are given (use --concat to join them into one)");
  spec.stride = a.stride;
  spec.max_frames = a.max_frames;

  const std::filesystem::path out = a.out;
  std::filesystem::create_directories(out / "pairs");
  std::vector<ev::EvalSequence> seqs;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const ev::OpenedSource& s = sources[i];
    ev::PairSetInfo info;
    spec.sequence_id = i < a.sequence_ids.size() ? a.sequence_ids[i] : std::string();
    auto pairs = ev::build_pairs(s, spec, &info);
    if (!info.notice.empty()) std::fprintf(stderr, "NOTICE: %s: %s\n", s.label.c_str(), info.notice.c_str());
    std::printf("%s: %zu frames; %s: %zu positives, %zu negatives; time rule dropped %zu positives, %zu negatives "
                "-> %zu positives, %zu negatives\n",
                s.label.c_str(), s.source->size(), info.origin.c_str(), info.before.positives, info.before.negatives,
                info.dropped.positives_dropped, info.dropped.negatives_dropped, info.after.positives,
                info.after.negatives);
    std::fflush(stdout);
    // Frame numbers of the folder (a sparse folder's scan numbers), as SSC's lists are written.
    ev::write_pairs(out / "pairs" / (s.label + ".txt"), ev::to_original_pairs(pairs, s.original_index));
    seqs.push_back({s.source, s.id, s.label, std::move(pairs)});
  }

  Bars bars;
  ev::PairEvalOptions po;
  po.describe.cache_dir = a.no_cache ? std::filesystem::path() : (a.cache.empty() ? out / "cache" : std::filesystem::path(a.cache));
  po.describe.threads = a.threads;
  po.side = ev::perturb_side_from_string(a.side);
  po.out_dir = out;
  po.plots = !a.no_plots;

  // Describe-time bookkeeping of unperturbed scans, per method (for the timing table).
  std::vector<double> describe_s(methods.size(), 0.0);
  std::vector<std::size_t> described(methods.size(), 0);
  auto account = [&](const ev::DescribeStats& st) {
    for (std::size_t m = 0; m < methods.size(); ++m) {
      describe_s[m] += st.methods[m].describe_seconds;
      described[m] += st.methods[m].computed;
    }
  };
  // Fill the cache in one pass per sequence: every frame loaded (rendered) once for all methods
  // and perturbations.
  if (!po.describe.cache_dir.empty()) {
    std::vector<ev::PerturbConfig> perturbations;
    if (!a.skip_plain) perturbations.push_back({});
    for (const auto& run : perturbed_runs(a)) perturbations.push_back(run.first);
    for (const auto& s : seqs) {
      std::vector<ev::DescribeStats> st;
      if (!perturbations.empty()) {
        ev::prefetch_descriptors(*s.source, s.id, methods, ev::frames_of(s.pairs), perturbations, po.describe,
                                 bars.factory()(s.label + " describe pair frames"), &st);
        bars.finish();
        if (!perturbations[0].active()) account(st[0]);
      }
      if (a.recall || a.timing) {
        ev::prefetch_descriptors(*s.source, s.id, methods, ev::subsample_frames(s.source->size(), a.stride, a.max_frames),
                                 {ev::PerturbConfig{}}, po.describe, bars.factory()(s.label + " describe all frames"), &st);
        bars.finish();
        account(st[0]);
      }
    }
  }

  std::string tables;
  std::vector<ev::PairEvalResult> results;
  std::vector<std::string> robust_prefix;
  if (!a.skip_plain) {
    results.push_back(ev::run_pair_evaluation(seqs, methods, po, bars.factory()));
    bars.finish();
    tables += "### F1max / EP\n\n" + protocol_line(a) + "\n\n" + ev::f1_ep_table(results.back()) + "\n";
    const std::string yaw = ev::yaw_error_table(results.back());
    if (!yaw.empty())
      tables += "### Relative yaw error on the positives (degrees, median / 95th percentile)\n\n" + yaw + "\n";
  }
  std::vector<std::size_t> robust;
  for (const auto& [perturbation, prefix] : perturbed_runs(a)) {
    ev::PairEvalOptions pp = po;
    pp.describe.perturbation = perturbation;
    results.push_back(ev::run_pair_evaluation(seqs, methods, pp, bars.factory()));
    bars.finish();
    robust.push_back(results.size() - 1);
    robust_prefix.push_back(prefix);
  }
  if (!robust.empty()) {
    std::vector<const ev::PairEvalResult*> rr;
    for (auto i : robust) rr.push_back(&results[i]);
    tables += "### Robustness (F1max)\n\n" + protocol_line(a, rr) + "\n\n" +
              ev::f1_table(rr, robust_prefix) + "\n";
  }
  std::vector<const ev::PairEvalResult*> all;
  for (const auto& r : results) all.push_back(&r);
  if (!all.empty()) dsc::write_file_atomic(out / "results.csv", ev::pair_results_csv(all));

  if (a.recall || a.timing) {
    // Every frame of every source (stride/max-frames applied), described once per method.
    std::vector<std::vector<std::vector<dsc::Descriptor>>> desc(seqs.size());
    std::vector<dsc::eval::DescribeStats> stats(seqs.size());
    ev::DescribeOptions dopt = po.describe;
    for (std::size_t s = 0; s < seqs.size(); ++s) {
      const auto frames = ev::subsample_frames(seqs[s].source->size(), a.stride, a.max_frames);
      auto f = bars.factory();
      desc[s] = ev::describe_frames(*seqs[s].source, seqs[s].id, methods, frames, dopt, f(seqs[s].label + " describe all"),
                                    &stats[s]);
      bars.finish();
      account(stats[s]);
    }
    if (a.recall) {
      std::vector<ev::RecallRow> rows;
      for (std::size_t m = 0; m < methods.size(); ++m)
        for (std::size_t s = 0; s < seqs.size(); ++s) {
          auto d = desc[s][m];
          d.resize(a.max_frames ? std::min(d.size(), a.max_frames) : d.size());
          rows.push_back({methods[m].name, seqs[s].label,
                          ev::evaluate_recall(*methods[m].method, d, seqs[s].source->trajectory(), {}, a.threads)});
        }
      tables += "### Top-k recall (R@1 / R@1%)\n\nretrieval: database = frames more than 50 before the query, true "
                "match within 5 m, k(1%) = round(1% of the sequence's frames); keys searched exactly, re-ranked by "
                "similarity where the key is not final\n\n" +
                ev::recall_table(rows) + "\n";
      dsc::write_file_atomic(out / "recall.csv", ev::recall_csv(rows));
    }
    if (a.timing) {
      std::vector<ev::TimingResult> rows;
      for (std::size_t m = 0; m < methods.size(); ++m) {
        std::vector<const dsc::Descriptor*> db;
        for (std::size_t s = 0; s < seqs.size(); ++s)
          for (const auto& d : desc[s][m])
            if (!d.empty()) db.push_back(&d);
        ev::TimingConfig tc;
        tc.queries = a.timing_queries;
        tc.seed = a.timing_seed;
        rows.push_back(ev::time_retrieval(*methods[m].method, db, tc));
        rows.back().describe_ms = described[m] ? 1e3 * describe_s[m] / static_cast<double>(described[m]) : 0.0;
      }
      tables += "### Retrieval time (" + std::to_string(rows.empty() ? 0 : rows[0].database) + " frames, " +
                std::to_string(a.timing_queries) + " random top-1 queries, " + std::to_string(a.threads) +
                " describe threads; describe ms/frame is '-' when every descriptor came from the cache)\n\n" +
                ev::timing_table(rows) + "\n";
      dsc::write_file_atomic(out / "timing.csv", ev::timing_csv(rows));
    }
  }
  std::printf("\n%s", tables.c_str());
  dsc::write_file_atomic(out / "tables.md", tables);
  std::printf("wrote %s/{tables.md,results.csv,pairs/,scores/%s}\n", out.string().c_str(), a.no_plots ? "" : ",plots/");
  return 0;
}

}  // namespace

DSC_COMMAND("eval", "Evaluate methods: F1max/EP on pair lists, robustness, top-k recall, retrieval time",
            [](CLI::App& sub) {
              auto a = std::make_shared<EvalArgs>();
              dsc::cli::add_input_options(sub, a->input, true);
              sub.add_option("--sim", a->sim, "simulate along these real KITTI trajectories, e.g. 00,02,05,06,07,08");
              dsc::cli::add_sim_options(sub, a->simulator);
              sub.add_flag("--concat", a->concat,
                           "evaluate all sources as ONE sequence (parts far apart: every cross pair is a negative)");
              sub.add_option("--methods", a->methods, "comma-separated: dsc,sc,isc,m2dp,iris,ssc or all (ssc needs labelled scans); dsc-yawN: DSC with N yaw hypotheses (docs/model.md)")->capture_default_str();
              dsc::cli::add_model_options(sub, a->network);
              sub.add_option("--pairs", a->pairs,
                             "neg_K: SSC's list of the sequence (its name, or --sequence-id), generated with SSC's "
                             "rule where missing (printed; a loud notice for a name that is no KITTI number); "
                             "generated: always SSC's rule")
                  ->capture_default_str();
              sub.add_option("--sequence-id", a->sequence_ids,
                             "the KITTI sequence number whose SSC list a --sequence folder uses (e.g. 07 for a "
                             "folder named sim07); one per --sequence, in order");
              sub.add_option("--pairs-file", a->pairs_file,
                             "the pair list to score (SSC format: query database label, the folder's frame numbers); "
                             "one sequence");
              sub.add_option("--pairs-root", a->pairs_root, "folder holding neg_K/NN.txt (default: $DSC_DATA/kitti/ssc_pairs, else "
                             "the SSC lists shipped in share/dsc/data)");
              sub.add_option("--pair-seed", a->pair_seed, "seed of generated negatives")->capture_default_str();
              sub.add_option("--perturb-seed", a->perturb_seed, "seed of the random yaw / occlusion / label noise of each frame")
                  ->capture_default_str();
              sub.add_option("--timing-seed", a->timing_seed, "seed of the timing table's random queries")
                  ->capture_default_str();
              sub.add_option("--seed,--negatives-seed", a->legacy_seed, "all three seeds")->group("");  // older spelling
              sub.add_option("--time-rule", a->time_rule, "all | positives | none: which pairs <= --min-time-gap apart are dropped")
                  ->capture_default_str();
              sub.add_option("--min-time-gap", a->min_time_gap, "seconds")->capture_default_str();
              sub.add_option("--positive-distance", a->positive_distance, "metres")->capture_default_str();
              sub.add_option("--negative-distance", a->negative_distance, "metres")->capture_default_str();
              sub.add_option("--min-index-gap", a->min_index_gap, "frames (positives of generated pairs)")->capture_default_str();
              sub.add_flag("--rotate", a->rotate, "also evaluate with random yaw per frame (robust table)");
              sub.add_flag("--occlude", a->occlude, "also evaluate with a random 30-degree sector removed per frame");
              sub.add_option("--label-noise", a->label_noise,
                             "also evaluate with noisy labels: this fraction of points given a random other class");
              sub.add_option("--label-confusion", a->label_confusion,
                             "noisy-label run: this fraction of points of a confusable class given its partner "
                             "(road/sidewalk, building/fence, vegetation/terrain, pole/trunk, ...; docs/baselines.md)");
              sub.add_option("--perturb-side", a->side, "both (SSC) | query: which frames of a pair are perturbed")
                  ->capture_default_str();
              sub.add_flag("--skip-plain", a->skip_plain, "only the perturbed runs");
              sub.add_option("--stride", a->stride, "quick runs: use only frames i % N == 0")->capture_default_str();
              sub.add_option("--max-frames", a->max_frames, "quick runs: use only the first N frames");
              sub.add_flag("--recall", a->recall, "also top-k recall (R@1, R@1%) over every frame");
              sub.add_flag("--timing", a->timing, "also the retrieval-time table over every frame of all sources");
              sub.add_option("--timing-queries", a->timing_queries, "random queries of the timing table")->capture_default_str();
              sub.add_option("--out", a->out, "output folder")->capture_default_str();
              sub.add_option("--cache", a->cache, "descriptor cache folder (default OUT/cache)");
              sub.add_flag("--no-cache", a->no_cache, "describe everything again, store nothing");
              sub.add_flag("--no-plots", a->no_plots, "skip the PNG plots");
              sub.add_option("--threads", a->threads, "worker threads")->capture_default_str();
              return [a] { return run_eval(*a); };
            });
