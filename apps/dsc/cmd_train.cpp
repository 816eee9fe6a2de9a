// `dsc train`: train the DSC network with the lazy quadruplet loss on simulated (or KITTI-layout)
// sequences; features are computed once and cached; docs/training.md explains every default.
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "default_recipe.hpp"
#include "recipe.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/eval/sources.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/sim/revisit_pass.hpp"
#include "dsc/sim/simulated_sequence.hpp"
#include "dsc/train.hpp"

namespace {

namespace fs = std::filesystem;

struct TrainArgs {
  std::string train = "01,03,04,09,10";
  std::string val = "val-city";  // data/val-city (eval::builtin_data): ranks runs as the test sequences do
  std::string sim_root, val_sim_root, sensor = "hdl64e", cache = "cache/features", out;
  std::string sim_seeds = "1";
  std::string randomized_seeds;  // more worlds, each with sim::randomized_world_profile
  std::uint64_t val_seed = 2;
  int val_stride = 2;
  std::string val_pairs = "protocol";
  bool no_val = false;
  dsc::train::TrainConfig c;
  std::string layout = "0x0", layout_readout = "grid";
  std::string eigen = "log", edge_frame = "sensor", positive = "closest", ablation = "none", validate_only;
  int k = 0;
  int revisit_passes = 0;
  int twin_passes = 0;
  dsc::sim::RevisitPassConfig revisit;
  std::string recipe;
  bool print_recipe = false;
  std::string network = "dsc";          // dsc | pointnetvlad
  std::string pnv_widths = "64,64,64,128,1024";
  std::string default_recipe_error;  // a broken built-in recipe fails `dsc train`, not every command
};

// What a recipe may not set: where a run writes and what it does instead of training.
const dsc::cli::RecipeOptions& recipe_options() {
  static const dsc::cli::RecipeOptions ro{{"recipe", "print-recipe", "out", "resume", "validate-only"},
                                          {{"seed", "train-seed"}}};
  return ro;
}
const dsc::cli::Recipe& default_recipe() {
  static const dsc::cli::Recipe r = dsc::cli::parse_recipe(kDefaultRecipe, "models/dsc-default.recipe.json (built in)");
  return r;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// "09" -> the simulator along KITTI 09's trajectory; anything with a '/' -> a KITTI-layout folder.
// (A trajectory folder without calib.txt, the shared data's 03, is simulated with KITTI 00's Tr:
// eval::open_simulated.)
// The sensor of world number `world` (0-based, --sim-seed worlds first, then --randomized-seed
// ones): --sensor is a list cycled over the worlds; "random" draws SensorConfig::randomized from
// the world's seed.
std::string world_sensor(const TrainArgs& a, std::size_t world, std::uint64_t seed) {
  const auto list = split(a.sensor);
  if (list.empty()) throw dsc::Error("--sensor: no sensor given");
  const std::string& s = list[world % list.size()];
  return s == "random" ? "random:" + std::to_string(seed) : s;
}

dsc::eval::OpenedSource open_source(const std::string& spec, const TrainArgs& a, std::uint64_t seed,
                                    const std::string& root, bool randomized = false,
                                    const std::string& sensor = std::string()) {
  if (spec.find('/') != std::string::npos) return dsc::eval::open_kitti(spec);
  dsc::cli::SimArgs sim;
  sim.root = root;
  sim.seed = seed;
  sim.sensor = sensor.empty() ? world_sensor(a, 0, seed) : sensor;
  if (randomized) sim.world_profile = "random";
  const dsc::eval::SimSourceOptions so = dsc::cli::sim_source_options(sim);
  if (fs::exists(so.root / spec / "poses.txt") && !fs::exists(so.root / spec / "calib.txt"))
    std::fprintf(stderr, "%s has no calib.txt: simulated with KITTI 00's velodyne->camera Tr\n",
                 (so.root / spec).string().c_str());
  if (randomized)
    std::fprintf(stderr, "sim-%s in world %llu, randomized profile: %s\n", spec.c_str(),
                 static_cast<unsigned long long>(seed),
                 dsc::sim::world_profile_summary(dsc::sim::randomized_world_profile(seed, spec)).c_str());
  return dsc::eval::open_simulated(spec, so);
}

// Another pass of the simulated source `plain`, named plain's label + `suffix`: rendered in
// plain's own world (the very World object, so the static world is that of the original pass
// whatever its profile), along sim::revisit_pass(trajectory, rc, seed mixed with k).
dsc::eval::OpenedSource open_pass(const dsc::eval::OpenedSource& plain, int k,
                                  const dsc::sim::RevisitPassConfig& rc, const std::string& suffix,
                                  const char* option) {
  const auto* sim = dynamic_cast<const dsc::sim::SimulatedSequence*>(plain.source.get());
  if (!sim)
    throw dsc::Error(std::string(option) + " needs simulated training sequences; " + plain.label + " is not one");
  const std::uint64_t seed = dsc::train::mix_seed(sim->seed(), 0x2E7151ull, static_cast<std::uint64_t>(k));
  dsc::eval::OpenedSource o;
  o.label = plain.label + suffix;
  o.source = std::make_shared<dsc::sim::SimulatedSequence>(
      sim->world_ptr(), dsc::sim::revisit_pass(sim->trajectory(), rc, seed), sim->raycaster().sensor(), sim->seed(),
      sim->name() + suffix);
  // The plain id names the simulator version (its first frame's hash); the pass adds its knobs.
  const std::string knobs = rc.describe();
  o.id = plain.id + suffix + "-" + dsc::hex16(dsc::train::mix_seed(dsc::fnv1a(knobs), seed));
  return o;
}

// Revisit pass k (1-based): the configured perturbation, k times the time offset.
dsc::eval::OpenedSource open_revisit_pass(const dsc::eval::OpenedSource& plain, int k, const TrainArgs& a) {
  dsc::sim::RevisitPassConfig rc = a.revisit;
  rc.time_offset_s *= k;
  return open_pass(plain, k, rc, "-rev" + std::to_string(k), "--revisit-passes");
}

// Twin pass j (1-based): the drive's own poses, (revisit passes + j) times the time offset later,
// so that its parked cars and traffic are drawn apart from every revisit pass's.
dsc::eval::OpenedSource open_twin_pass(const dsc::eval::OpenedSource& plain, int j, const TrainArgs& a) {
  const int k = a.revisit_passes + j;
  const auto rc = dsc::sim::RevisitPassConfig::twin(a.revisit.time_offset_s * k);
  return open_pass(plain, k, rc, "-twin" + std::to_string(j), "--twin-passes");
}

bool ablation_requested(const std::string& a) { return a != "none"; }

std::function<int()> setup_train(CLI::App& sub) {
  auto a = std::make_shared<TrainArgs>();
  auto& c = a->c;
  sub.add_option("--train", a->train, "training sequences: simulated KITTI NN, or KITTI-layout folders")
      ->capture_default_str();
  sub.add_option("--val", a->val, "validation sequence: simulated NN or a built-in drive, or a KITTI-layout folder")
      ->capture_default_str();
  sub.add_flag("--no-val", a->no_val, "no validation (the last epoch's model is the best)");
  sub.add_option("--val-seed", a->val_seed, "simulator seed of the validation world (!= --sim-seed: unseen world)")
      ->capture_default_str();
  sub.add_option("--val-pairs", a->val_pairs,
                 "protocol: SSC's pairs (100 negatives/positive) over every --val-stride-th frame, as dsc eval; "
                 "revisits: the revisit frames against every --val-stride-th frame")
      ->capture_default_str();
  sub.add_option("--val-stride", a->val_stride, "validation frames: every N-th frame")
      ->capture_default_str();
  sub.add_option("--sim-root", a->sim_root, "folder of NN/poses.txt,times.txt,calib.txt (default: $DSC_DATA/kitti/sequences, else "
                 "the KITTI 00-10 ground truth shipped in share/dsc/data)");
  sub.add_option("--val-sim-root", a->val_sim_root,
                 "--sim-root of the validation sequence (default: --sim-root, then the shipped share/dsc/data, "
                 "which holds val-city and demo)");
  sub.add_option("--sim-seed", a->sim_seeds,
                 "simulator seed(s) of the training worlds (eval uses 0); a list (1,3) trains on each drive in "
                 "each of these worlds")
      ->capture_default_str();
  sub.add_option("--randomized-seed", a->randomized_seeds,
                 "more training worlds (a list: 5,6): each simulated drive also in each of these worlds with a "
                 "randomized world profile (docs/training.md, domain randomisation)");
  sub.add_option("--sensor", a->sensor,
                 "simulated sensor preset, or a list cycled over the worlds (--sim-seed worlds first); "
                 "'random' draws a randomized LiDAR from the world's seed")
      ->capture_default_str();
  sub.add_option("--cache", a->cache, "segment feature cache folder")->capture_default_str();
  sub.add_option("--out", a->out,
                 "output folder (checkpoint/, best.dscm, last.dscm, train_log.csv, train_curve.png); "
                 "required unless --epochs 0 or --validate-only");
  sub.add_flag("--resume", c.resume, "continue from OUT/checkpoint");
  sub.add_option("--epochs", c.epochs, "epochs (0: fill the feature cache, print the tuple counts and stop)")
      ->capture_default_str();
  sub.add_option("--tuples-per-epoch", c.tuples_per_epoch, "tuples (queries) per epoch")->capture_default_str();
  sub.add_option("--batch", c.tuples_per_step, "tuples per optimiser step")->capture_default_str();
  sub.add_option("--lr", c.learning_rate, "Adam learning rate")->capture_default_str();
  sub.add_option("--final-lr", c.final_lr_fraction, "cosine schedule ends at lr * this")->capture_default_str();
  sub.add_option("--weight-decay", c.weight_decay, "Adam weight decay")->capture_default_str();
  sub.add_option("--positives", c.tuples.num_positives, "positives per tuple (P)")->capture_default_str();
  sub.add_option("--negatives", c.tuples.num_negatives, "negatives per tuple (N)")->capture_default_str();
  sub.add_option("--hard", c.tuples.hard_negatives, "of the N, hardest from the mining table")->capture_default_str();
  sub.add_option("--mining-pool", c.mining_pool, "frames described per epoch for hard mining")->capture_default_str();
  sub.add_option("--hard-from-epoch", c.hard_from_epoch, "first epoch (0-based) with hard mining")->capture_default_str();
  sub.add_option("--positive-distance", c.tuples.positive_distance, "m")->capture_default_str();
  sub.add_option("--negative-distance", c.tuples.negative_distance, "m")->capture_default_str();
  sub.add_option("--min-positive-gap", c.tuples.min_positive_gap, "frames between query and positive")
      ->capture_default_str();
  sub.add_option("--positive-min-time", c.tuples.positive_min_time_s,
                 "s between query and positive (30: only revisits / other passes, the evaluation's rule)")
      ->capture_default_str();
  sub.add_option("--revisit-passes", a->revisit_passes,
                 "simulated revisit passes per training drive, joined to the drive as one sequence (0: none)")
      ->capture_default_str();
  sub.add_option("--revisit-lateral", a->revisit.lateral_amplitude_m, "revisit pass: max lateral offset (m)")
      ->capture_default_str();
  sub.add_option("--revisit-yaw", a->revisit.yaw_jitter_deg, "revisit pass: max yaw jitter (deg)")
      ->capture_default_str();
  sub.add_option("--revisit-reverse", a->revisit.reverse_fraction,
                 "revisit pass: share of stretches driven in reverse (yaw + pi)")
      ->capture_default_str();
  sub.add_option("--revisit-time-offset", a->revisit.time_offset_s, "revisit pass k: times + k * this (s)")
      ->capture_default_str();
  sub.add_option("--twin-passes", a->twin_passes,
                 "passes along the drive's very poses, later (only parked cars and traffic differ), joined "
                 "like the revisit passes (0: none)")
      ->capture_default_str();
  sub.add_option("--alpha", c.loss.alpha, "margin of the query-negative term")->capture_default_str();
  sub.add_option("--beta", c.loss.beta, "margin of the other-negative term")->capture_default_str();
  sub.add_option("--positive", a->positive, "closest | mean | first | farthest")->capture_default_str();
  sub.add_option("--yaw-prob", c.augment.yaw_probability, "probability of a random yaw")->capture_default_str();
  sub.add_option("--yaw-max", c.augment.yaw_max_deg, "random yaw drawn in [-this, this) degrees (180: any heading)")
      ->capture_default_str();
  sub.add_option("--occlusion-prob", c.augment.occlusion_probability, "probability of a 30 deg occlusion")
      ->capture_default_str();
  sub.add_option("--jitter", c.augment.jitter_sigma, "centroid jitter sigma (m)")->capture_default_str();
  sub.add_option("--dropout-prob", c.augment.dropout_probability,
                 "probability of segment dropout (each valid segment dropped at a rate in [0, --dropout-max))")
      ->capture_default_str();
  sub.add_option("--dropout-max", c.augment.dropout_max, "upper end of the segment dropout rate")
      ->capture_default_str();
  sub.add_option("--k", a->k, "k of both kNN graphs (default: the model's)");
  sub.add_option("--clusters", c.network.netvlad_clusters, "NetVLAD clusters")->capture_default_str();
  sub.add_option("--network", a->network,
                 "dsc | pointnetvlad (the PointNetVLAD baseline on 4096 prepared points per scan, "
                 "docs/baselines.md; the --pnv-* options)")
      ->capture_default_str();
  sub.add_option("--pnv-widths", a->pnv_widths, "PointNetVLAD: widths of the shared per-point MLP")
      ->capture_default_str();
  sub.add_option("--pnv-clusters", c.pointnetvlad.netvlad_clusters, "PointNetVLAD: NetVLAD clusters")
      ->capture_default_str();
  sub.add_option("--pnv-points", c.pointnetvlad.input.num_points, "PointNetVLAD: points per scan")
      ->capture_default_str();
  sub.add_option("--eigen", a->eigen, "eigenvalue transform raw | log | ratios")->capture_default_str();
  sub.add_option("--edge-frame", a->edge_frame,
                 "first Euclidean EdgeConv: sensor (the paper) | polar (exactly yaw-invariant, docs/model.md)")
      ->capture_default_str();
  sub.add_option("--layout", a->layout,
                 "layout pooling SECTORSxRINGS, e.g. 8x6 (not in the paper; 0x0: off; docs/model.md)")
      ->capture_default_str();
  sub.add_option("--layout-readout", a->layout_readout,
                 "grid (anchored at the heading) | fourier (DFT magnitude along the sectors: yaw-invariant "
                 "with --edge-frame polar) | fourier-phase (those magnitudes and the relative phase of neighbouring rings, "
                 "as invariant)")
      ->capture_default_str();
  sub.add_option("--layout-width", c.network.layout_width, "width of the layout pooling's per-node feature")
      ->capture_default_str();
  sub.add_option("--max-height-elevation", c.network.max_height_elevation_deg,
                 "cap the segment height at r tan(this many degrees) so that sensors with other fields of view "
                 "agree (0: off)")
      ->capture_default_str();
  sub.add_option("--max-height-unit", c.network.max_height_unit,
                 "segment height input: each node's highest point z / this (metres) as a 4th Euclidean input "
                 "(not in the paper; 0: off; docs/model.md)")
      ->capture_default_str();
  sub.add_option("--signature-weight", c.network.signature_weight,
                 "weight of the yaw signatures in the similarity the saved models are used with (dsc-sigP; "
                 "0: L2 only, the paper's); written into the model files, not used by training or its "
                 "validation (docs/model.md)")
      ->capture_default_str();
  sub.add_option("--ablate", a->ablation, "feature ablation: none | yaw-invariant | no-eigen (docs/training.md)")
      ->capture_default_str();
  sub.add_option("--validate-only", a->validate_only, "score this model file on the validation set and stop");
  sub.add_option("--train-seed", c.seed, "seed of the network's initialisation, the tuples and the augmentation")
      ->capture_default_str();
  sub.add_option("--seed", c.seed, "same as --train-seed")->group("");  // the older spelling, hidden
  sub.add_option("--threads", c.threads, "torch threads (OpenBLAS: 1)")->capture_default_str();
  sub.add_option("--near-negatives", c.tuples.near_negatives,
                 "of the negatives, this many from the query's own drive --negative-distance to "
                 "--near-negative-max away")
      ->capture_default_str();
  sub.add_option("--near-negative-max", c.tuples.near_negative_max, "outer radius of the near negatives (m)")
      ->capture_default_str();
  sub.add_option("--average-last", c.average_last,
                 "also write average.dscm: the mean of the weights at the end of the last N epochs (0: off)")
      ->capture_default_str();
  sub.add_option("--time-budget", c.time_budget_s, "stop before an epoch that would pass this many seconds")
      ->capture_default_str();
  sub.add_option("--stop-after", c.stop_after_epochs, "stop after this many epochs (resume later)");
  sub.add_option("--recipe", a->recipe,
                 "JSON file of options (keys: these options without --; models/dsc-default.recipe.json is the "
                 "shipped model's and these defaults); options given here win over it");
  sub.add_flag("--print-recipe", a->print_recipe, "print the recipe in effect (defaults, --recipe, options) and stop");
  try {
    dsc::cli::set_recipe_defaults(sub, default_recipe(), recipe_options());
  } catch (const dsc::Error& e) {
    a->default_recipe_error = e.what();
  }
  return [a, &sub] {
    if (!a->default_recipe_error.empty()) throw dsc::Error(a->default_recipe_error, dsc::Error::Kind::Internal);
    std::optional<dsc::cli::Recipe> file;
    if (!a->recipe.empty()) {
      file = dsc::cli::read_recipe(a->recipe);
      dsc::cli::apply_recipe(sub, *file, recipe_options());
    }
    if (a->print_recipe) {
      std::fputs(dsc::cli::effective_recipe(sub, default_recipe(), file ? &*file : nullptr, recipe_options()).c_str(),
                 stdout);
      return 0;
    }
    auto cfg = a->c;
    cfg.out_dir = a->out;
    cfg.network.eigen_transform = dsc::eigen_transform_from_string(a->eigen);
    cfg.network.euclidean_frame = dsc::edge_frame_from_string(a->edge_frame);
    cfg.network.layout_readout = dsc::layout_readout_from_string(a->layout_readout);
    cfg.loss.positive = dsc::train::positive_choice_from_string(a->positive);
    if (a->k > 0) cfg.network.k_euclidean = cfg.network.k_eigen = a->k;
    {
      int sectors = -1, rings = -1;
      char x = 0, rest = 0;
      if (std::sscanf(a->layout.c_str(), "%d%c%d%c", &sectors, &x, &rings, &rest) != 3 || x != 'x')
        throw dsc::Error("--layout: expected SECTORSxRINGS such as 8x6, got '" + a->layout + "'");
      cfg.network.layout_sectors = sectors;
      cfg.network.layout_rings = rings;
    }
    cfg.network.validate();
    const auto& fc = cfg.network.features;
    if (a->network != "dsc" && a->network != "pointnetvlad")
      throw dsc::Error("--network: dsc | pointnetvlad, got '" + a->network + "'");
    const bool pnv = a->network == "pointnetvlad";
    if (pnv) {
      cfg.pointnetvlad.mlp_widths.clear();
      for (const auto& w : split(a->pnv_widths)) {
        try {
          cfg.pointnetvlad.mlp_widths.push_back(std::stoi(w));
        } catch (const std::exception&) {
          throw dsc::Error("--pnv-widths: '" + w + "' is not a width");
        }
      }
      cfg.pointnetvlad.validate();
      if (ablation_requested(a->ablation) || cfg.resume)
        throw dsc::Error("--network pointnetvlad: --ablate and --resume are for the DSC network");
    }
    const auto& pin = cfg.pointnetvlad.input;
    std::vector<dsc::train::SequencePoints> training_points;
    std::unique_ptr<dsc::train::PointValidationSet> val_points;
    const auto ablation = dsc::train::feature_ablation_from_string(a->ablation);

    // Cheap checks first: the model to validate and the options it needs, before any drive is
    // simulated or read.
    std::optional<dsc::DscMethod> model_to_validate;
    if (!a->validate_only.empty()) {
      if (a->no_val || a->val.empty()) throw dsc::Error("--validate-only needs a validation set (--val)");
      if (pnv) throw dsc::Error("--validate-only: score a PointNetVLAD model with dsc eval --methods pointnetvlad");
      model_to_validate = dsc::DscMethod::load(a->validate_only);
    } else if (cfg.epochs != 0 && a->out.empty()) {
      throw dsc::Error("--out is required to train");
    }

    std::vector<dsc::train::SequenceFeatures> training;
    const auto t0 = std::chrono::steady_clock::now();
    if (a->revisit_passes < 0) throw dsc::Error("--revisit-passes must be >= 0");
    if (a->twin_passes < 0) throw dsc::Error("--twin-passes must be >= 0");
    a->revisit.validate();
    auto parse_seeds = [](const std::string& list, const char* option) {
      std::vector<std::uint64_t> out;
      for (const auto& t : split(list)) {
        try {
          std::size_t used = 0;
          out.push_back(std::stoull(t, &used));
          if (used != t.size()) throw std::invalid_argument(t);
        } catch (const std::exception&) {
          throw dsc::Error(std::string(option) + ": '" + t + "' is not a seed (a list like 1,3)");
        }
      }
      return out;
    };
    const std::vector<std::uint64_t> seeds = parse_seeds(a->sim_seeds, "--sim-seed");
    const std::vector<std::uint64_t> randomized = parse_seeds(a->randomized_seeds, "--randomized-seed");
    if (seeds.empty()) throw dsc::Error("--sim-seed: no seed given");
    struct Drive {
      std::string spec;
      std::uint64_t seed;
      bool randomized;
      std::string sensor;
      // Appended to the sequence name. One world keeps the names of earlier runs (their
      // checkpoints resume); several worlds name each simulated drive's world. A KITTI-layout
      // folder is read once and has none.
      std::string world;
    };
    std::vector<Drive> drives;  // every drive in every world
    const bool several_worlds = seeds.size() + randomized.size() > 1;
    auto world_name = [&](std::uint64_t seed, bool random_world) {
      return several_worlds ? "-s" + std::to_string(seed) + (random_world ? "r" : "") : std::string();
    };
    // Scoring a model (--validate-only) needs the validation set only.
    for (const auto& spec : a->validate_only.empty() ? split(a->train) : std::vector<std::string>{}) {
      if (spec.find('/') != std::string::npos) {
        drives.push_back({spec, seeds[0], false, std::string(), std::string()});
        continue;
      }
      std::size_t w = 0;
      for (const auto seed : seeds) drives.push_back({spec, seed, false, world_sensor(*a, w++, seed), world_name(seed, false)});
      for (const auto seed : randomized)
        drives.push_back({spec, seed, true, world_sensor(*a, w++, seed), world_name(seed, true)});
    }
    for (const auto& [spec, seed, random_world, sensor, world] : drives) {
      const auto src = open_source(spec, *a, seed, a->sim_root, random_world, sensor);
      if (!sensor.empty() && spec == split(a->train).front())
        std::fprintf(stderr, "world %llu%s: sensor %s\n", static_cast<unsigned long long>(seed), random_world ? "r" : "",
                     sensor.c_str());
      // Extra passes are rendered for simulated drives; a KITTI-layout folder is used as it is.
      const bool folder = spec.find('/') != std::string::npos;
      if (folder && a->revisit_passes + a->twin_passes > 0)
        std::fprintf(stderr, "%s: a folder is used as it is (revisit and twin passes are for simulated drives)\n",
                     spec.c_str());
      std::vector<dsc::train::SequenceFeatures> passes;
      std::vector<dsc::train::SequencePoints> point_passes;
      for (int k = 0; k <= (folder ? 0 : a->revisit_passes + a->twin_passes); ++k) {
        const auto pass = k == 0                    ? src
                          : k <= a->revisit_passes ? open_revisit_pass(src, k, *a)
                                                    : open_twin_pass(src, k - a->revisit_passes, *a);
        dsc::cli::ProgressBar bar((pnv ? "points " : "features ") + pass.label);
        if (pnv) {
          point_passes.push_back(dsc::train::cached_points(*pass.source, pass.id, pin, a->cache, cfg.threads, bar.fn()));
          passes.push_back(dsc::train::ground_truth_only(point_passes.back()));
        } else {
          passes.push_back(dsc::train::cached_features(*pass.source, pass.id, fc, a->cache, cfg.threads, bar.fn()));
        }
        bar.finish();
      }
      if (pnv) {
        training_points.push_back(point_passes.size() == 1 ? std::move(point_passes[0])
                                                           : dsc::train::join_point_passes(point_passes, ""));
      }
      if (passes.size() == 1) {
        training.push_back(std::move(passes[0]));
        training.back().name += world;
      } else {
        const std::string twins = a->twin_passes > 0 ? "+" + std::to_string(a->twin_passes) + "twin" : "";
        training.push_back(dsc::train::join_passes(
            passes, passes[0].name + world + "+" + std::to_string(a->revisit_passes) + "rev" + twins));
      }
      dsc::train::apply_ablation(training.back(), ablation);
      if (pnv) training_points.back().name = training.back().name;
    }
    std::unique_ptr<dsc::train::ValidationSet> val;
    if (!a->no_val && !a->val.empty()) {
      const auto src = open_source(a->val, *a, a->val_seed, a->val_sim_root.empty() ? a->sim_root : a->val_sim_root);
      dsc::eval::GroundTruthConfig gt;
      std::vector<std::uint32_t> frames;
      std::vector<dsc::eval::Pair> pairs;
      std::vector<std::uint32_t> queries;
      if (a->val_pairs == "protocol") {
        pairs = dsc::train::protocol_validation_pairs(src.source->trajectory(), gt, a->val_stride);
        frames = dsc::eval::frames_of(pairs);
      } else if (a->val_pairs == "revisits") {
        queries = dsc::train::revisit_queries(src.source->trajectory(), gt);
        if (queries.empty()) throw dsc::Error("validation sequence " + a->val + " has no revisits (use --no-val)");
        frames = dsc::train::validation_frames(src.source->trajectory(), gt, queries, a->val_stride);
      } else {
        throw dsc::Error("--val-pairs: protocol | revisits, got '" + a->val_pairs + "'");
      }
      if (pnv) {
        if (a->val_pairs != "protocol") throw dsc::Error("--network pointnetvlad validates with --val-pairs protocol");
        dsc::cli::ProgressBar bar("points " + src.label + " (validation)");
        val_points = std::make_unique<dsc::train::PointValidationSet>();
        val_points->seq = dsc::train::cached_points(*src.source, src.id, pin, a->cache, cfg.threads, bar.fn(), frames);
        bar.finish();
        val_points->pairs = pairs;
      }
      dsc::cli::ProgressBar bar((pnv ? "ground truth " : "features ") + src.label + " (validation)");
      auto seq = pnv ? dsc::train::ground_truth_only(val_points->seq)
                     : dsc::train::cached_features(*src.source, src.id, fc, a->cache, cfg.threads, bar.fn(), frames);
      dsc::train::apply_ablation(seq, ablation);
      bar.finish();
      if (a->val_pairs == "protocol") {
        val = std::make_unique<dsc::train::ValidationSet>();
        val->seq = std::move(seq);
        val->pairs = std::move(pairs);
      } else {
        val = std::make_unique<dsc::train::ValidationSet>(
            dsc::train::make_validation_set(std::move(seq), gt, queries, a->val_stride));
      }
      const auto counts = dsc::eval::count_pairs(val->pairs);
      std::fprintf(stderr, "validation %s (seed %llu, %s pairs): %zu frames, %zu positive / %zu negative pairs\n",
                   src.id.c_str(), static_cast<unsigned long long>(a->val_seed), a->val_pairs.c_str(), frames.size(),
                   counts.positives, counts.negatives);
    }
    const double feature_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::size_t frames = 0;
    for (const auto& s : training) frames += s.size();
    std::fprintf(stderr, "%s of %zu training frames ready in %.1f s\n", pnv ? "points" : "features", frames, feature_s);
    if (cfg.epochs == 0 && a->validate_only.empty()) {
      const dsc::train::TrainingSet set(&training, cfg.tuples);
      std::size_t positives = 0;
      for (std::size_t q : set.queries()) positives += set.positives(q).size();
      std::printf("--epochs 0: features cached in %s; %zu training frames, %zu queries with a positive "
                  "(%.1f positives each)\n",
                  a->cache.c_str(), frames, set.queries().size(),
                  set.queries().empty() ? 0.0 : static_cast<double>(positives) / static_cast<double>(set.queries().size()));
      return 0;
    }
    if (a->validate_only.empty() && a->out.empty()) throw dsc::Error("--out is required to train");

    if (!a->validate_only.empty()) {
      if (!val) throw dsc::Error("--validate-only needs a validation set (--val)");
      const dsc::DscMethod& model = *model_to_validate;
      const auto m = dsc::train::validate(model, *val, cfg.threads);
      std::printf("validation of %s: F1max %.3f EP %.3f\n", a->validate_only.c_str(), m.f1_max, m.ep);
      // Every 30th frame the validation pairs use: how far descriptors move when segments go missing.
      std::vector<const dsc::SegmentFeatures*> sample;
      const auto used = dsc::eval::frames_of(val->pairs);
      for (std::size_t i = 0; i < used.size(); i += 30) sample.push_back(&val->seq.frames.at(used[i]));
      const auto rs = dsc::train::removal_sensitivity(model, sample, {0.05, 0.1, 0.2, 0.3}, {30, 60, 90}, cfg.seed,
                                                      cfg.threads);
      std::printf("removal sensitivity (mean L2 to the intact frame, %zu frames): scattered", rs.frames);
      for (std::size_t i = 0; i < rs.rates.size(); ++i)
        std::printf(" %.0f%% %.3f", 100 * rs.rates[i], rs.random_distance[i]);
      std::printf(", wedge");
      for (std::size_t i = 0; i < rs.wedges_deg.size(); ++i)
        std::printf(" %.0f deg %.3f", rs.wedges_deg[i], rs.wedge_distance[i]);
      std::printf("\n");
      return 0;
    }
    if (pnv) {
      if (val_points) {
        const auto m0 = dsc::train::validate(dsc::PointNetVladMethod::random_init(cfg.seed, cfg.pointnetvlad), *val_points);
        std::fprintf(stderr, "validation of the initial (random) network: F1max %.3f EP %.3f\n", m0.f1_max, m0.ep);
      }
    } else if (val && !cfg.resume) {
      const auto m0 = dsc::train::validate(dsc::DscMethod::random_init(cfg.seed, cfg.network), *val, cfg.threads);
      std::fprintf(stderr, "validation of the initial (random) network: F1max %.3f EP %.3f\n", m0.f1_max, m0.ep);
    }
    dsc::cli::ProgressBar bar("train");
    const auto r = pnv ? dsc::train::train_pointnetvlad(cfg, training_points, val_points.get(), bar.fn())
                       : dsc::train::train(cfg, training, val.get(), bar.fn());
    bar.finish();
    std::printf("epoch  lr        loss    active  val_F1  val_EP  s/epoch  tuples/s\n");
    for (const auto& e : r.epochs)
      std::printf("%5d  %.2e  %.4f  %.3f   %.3f   %.3f   %7.1f  %.2f\n", e.epoch, e.learning_rate, e.loss, e.active,
                  e.val_f1, e.val_ep, e.seconds, e.tuples_per_s);
    std::printf("best epoch %d (validation F1max %.3f): %s\nlast: %s\n", r.best_epoch, r.best_val_f1,
                r.best_model.string().c_str(), r.last_model.string().c_str());
    if (!r.average_model.empty() && !r.epochs.empty() && r.epochs.back().averaged > 0)
      std::printf("weight average of the last %d epochs (validation F1max %.3f): %s\n", r.epochs.back().averaged,
                  r.epochs.back().average_val_f1, r.average_model.string().c_str());
    return 0;
  };
}

}  // namespace

DSC_COMMAND("train", "Train the DSC network (lazy quadruplet loss) on simulated or KITTI-layout sequences",
            setup_train);
