#include "dsc/eval/sources.hpp"

#include <algorithm>
#include <cstdlib>
#include <unordered_map>

#include "dsc/error.hpp"
#include "dsc/eval/harness.hpp"
#ifdef DSC_HAVE_IO
#include "dsc/io.hpp"
#endif
#ifdef DSC_HAVE_SIM
#include "dsc/sim/demo_trajectory.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/sim/simulated_sequence.hpp"
#endif

namespace dsc::eval {

#ifdef DSC_HAVE_SIM
namespace {
std::string hash_cloud(const PointCloud& c) {
  return fingerprint(std::string(reinterpret_cast<const char*>(c.points.data()), c.points.size() * sizeof(Point)));
}
}  // namespace
#endif

std::filesystem::path default_shared_data() {
  if (const char* env = std::getenv("DSC_SHARED_DATA")) return env;
  return std::filesystem::path(DSC_EVAL_SOURCE_DIR).parent_path() / "shared" / "data";
}

std::filesystem::path builtin_data() { return std::filesystem::path(DSC_EVAL_SOURCE_DIR) / "data"; }

OpenedSource open_kitti(const std::filesystem::path& dir, bool allow_sparse) {
#ifdef DSC_HAVE_IO
  io::KittiSequenceOptions opt;
  opt.allow_sparse = allow_sparse;
  auto seq = std::make_shared<io::KittiSequence>(dir, opt);
  OpenedSource o;
  o.label = seq->name();
  std::string identity = std::filesystem::weakly_canonical(seq->dir()).string() + "|" + std::to_string(seq->size());
  if (seq->size() > 0) {
    std::error_code ec;
    identity += "|" + std::to_string(std::filesystem::file_size(seq->frame_path(0), ec));
  }
  if (seq->sparse()) {
    for (std::size_t i = 0; i < seq->size(); ++i) {
      o.original_index.push_back(seq->frame_index(i));
      identity += "," + std::to_string(seq->frame_index(i));
    }
  }
  o.id = "kitti-" + o.label + "-" + fingerprint(identity);
  o.source = std::move(seq);
  return o;
#else
  (void)allow_sparse;
  throw Error("reading KITTI folders needs src/io, which this build lacks: " + dir.string());
#endif
}

OpenedSource open_simulated(const std::string& sequence, const SimSourceOptions& options) {
#if defined(DSC_HAVE_SIM) && defined(DSC_HAVE_IO)
  auto dir = options.root / sequence;
  if (!std::filesystem::exists(dir / "poses.txt")) {
    const auto builtin = builtin_data() / sequence;
    if (!std::filesystem::exists(builtin / "poses.txt"))
      throw file_error((dir / "poses.txt").string(),
                       "no trajectory to simulate along (see --sim-root; the built-in ones are in " +
                           builtin_data().string() + ")");
    dir = builtin;
  }
  if (options.world_profile != "kitti" && options.world_profile != "none" && options.world_profile != "random")
    throw Error("world profile must be kitti, none or random, not '" + options.world_profile + "'");
  sim::WorldProfile profile;  // none: no changes
  if (options.world_profile == "random") profile = sim::randomized_world_profile(options.seed, sequence);
  if (options.world_profile == "kitti") profile = sim::kitti_profile_of(sequence);
  Trajectory traj = io::read_trajectory(dir);
  // A folder without calib.txt (the shared data's 03) would give Tr = identity: camera poses
  // taken as LiDAR poses, the path running vertically through the world, the heading lost. Such
  // a trajectory is simulated with KITTI 00's Tr (the real calibrations differ by well under a
  // degree), and its id says so.
  const bool default_tr = !std::filesystem::exists(dir / "calib.txt");
  if (default_tr) traj.Tr = sim::kitti_tr();
  auto sim = std::make_shared<sim::SimulatedSequence>(
      std::move(traj), sim::apply_world_profile(profile),
      sim::SensorConfig::preset(options.sensor), options.seed, "sim-" + sequence);
  OpenedSource o;
  o.label = sequence;
  // The first rendered frame identifies the simulator version and configuration; a profile
  // (which may change nothing frame 0 sees) is named too. Sequences without one keep their id.
  const std::string summary = sim::world_profile_summary(profile);
  o.id = "sim-" + sequence + "-s" + std::to_string(options.seed) + "-" + options.sensor + "-" +
         (default_tr ? "kittiTr-" : "") + hash_cloud(sim->frame(0)).substr(0, 12) +
         (summary.empty() ? "" : "-w" + fingerprint(summary).substr(0, 8));
  o.source = std::move(sim);
  return o;
#else
  (void)options;
  throw Error("the simulator (src/sim) is not in this build; cannot simulate sequence " + sequence);
#endif
}

ConcatSource::ConcatSource(std::vector<std::shared_ptr<const FrameSource>> parts, std::string name, double offset_m,
                           double offset_s)
    : parts_(std::move(parts)), name_(std::move(name)) {
  double t0 = 0;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const Trajectory& t = parts_[k]->trajectory();
    if (t.size() != parts_[k]->size() || !t.has_times())
      throw Error("concatenation needs poses and times for every frame of '" + parts_[k]->name() + "'");
    if (k == 0) trajectory_.Tr = t.Tr;
    starts_.push_back(trajectory_.size());
    double tmax = t0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      Eigen::Matrix4d P = t.camera_poses[i];
      P(0, 3) += offset_m * static_cast<double>(k);
      trajectory_.camera_poses.push_back(P);
      trajectory_.times.push_back(t.times[i] + t0);
      tmax = std::max(tmax, t.times[i] + t0);
    }
    t0 = tmax + offset_s;
  }
}

std::size_t ConcatSource::part_of(std::size_t i) const {
  if (i >= size()) throw Error("ConcatSource: frame " + std::to_string(i) + " out of range");
  return static_cast<std::size_t>(std::upper_bound(starts_.begin(), starts_.end(), i) - starts_.begin()) - 1;
}

PointCloud ConcatSource::frame(std::size_t i) const {
  const std::size_t k = part_of(i);
  return parts_[k]->frame(i - starts_[k]);
}

OpenedSource concat_sources(const std::vector<OpenedSource>& parts) {
  std::vector<std::shared_ptr<const FrameSource>> srcs;
  OpenedSource o;
  std::string ids;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const auto& p = parts[k];
    // Original indices run on per part, 10^7 apart, so index gaps across parts are huge.
    for (std::size_t i = 0; i < p.source->size(); ++i)
      o.original_index.push_back(k * 10000000u + (p.original_index.empty() ? i : p.original_index[i]));
    srcs.push_back(p.source);
    o.label += (o.label.empty() ? "" : "+") + p.label;
    ids += p.id + ";";
  }
  o.source = std::make_shared<ConcatSource>(srcs, o.label);
  o.id = "concat-" + fingerprint(ids);
  return o;
}

std::vector<Pair> to_local_pairs(const std::vector<Pair>& pairs, const std::vector<std::size_t>& original_index) {
  if (original_index.empty()) return pairs;
  std::unordered_map<std::size_t, std::uint32_t> local;
  for (std::size_t i = 0; i < original_index.size(); ++i) local[original_index[i]] = static_cast<std::uint32_t>(i);
  std::vector<Pair> out;
  for (const auto& p : pairs) {
    auto q = local.find(p.query), d = local.find(p.database);
    if (q != local.end() && d != local.end()) out.push_back({q->second, d->second, p.label});
  }
  return out;
}

std::vector<std::uint32_t> subsample_frames(std::size_t size, std::size_t stride, std::size_t max_frames) {
  if (stride == 0) throw Error("stride must be >= 1");
  std::vector<std::uint32_t> f;
  const std::size_t n = max_frames ? std::min(size, max_frames) : size;
  for (std::size_t i = 0; i < n; i += stride) f.push_back(static_cast<std::uint32_t>(i));
  return f;
}

std::vector<Pair> build_pairs(const OpenedSource& source, const PairSpec& spec, PairSetInfo* info) {
  PairSetInfo inf;
  const Trajectory& traj = source.source->trajectory();
  if (traj.size() != source.source->size())
    throw Error("source '" + source.label + "' has " + std::to_string(source.source->size()) + " frames but " +
                std::to_string(traj.size()) + " poses: the evaluation needs a pose per frame");
  const bool subsampled = spec.stride > 1 || (spec.max_frames && spec.max_frames < traj.size());
  const auto frames = subsample_frames(traj.size(), spec.stride, spec.max_frames);
  GroundTruthConfig gt = spec.gt;
  std::vector<Pair> pairs;
  bool generate = spec.kind == "generated";
  if (!generate) {
    if (spec.kind.rfind("neg_", 0) != 0)
      throw Error("--pairs must be neg_K (an SSC list, e.g. neg_100) or generated, not '" + spec.kind + "'");
    try {
      gt.negatives_per_positive = std::stoi(spec.kind.substr(4));
    } catch (const std::exception&) {
      throw Error("--pairs " + spec.kind + ": K of neg_K must be a number");
    }
    const auto file = spec.root / spec.kind / (source.label + ".txt");
    if (std::filesystem::exists(file)) {
      pairs = to_local_pairs(read_pairs(file), source.original_index);
      for (const auto& p : pairs)
        if (p.query >= traj.size() || p.database >= traj.size())
          throw file_error(file.string(), "pair " + std::to_string(p.query) + " " + std::to_string(p.database) +
                                              " is beyond the " + std::to_string(traj.size()) + " frames of " +
                                              source.label);
      if (subsampled) pairs = restrict_pairs(pairs, frames);
      inf.origin = "SSC list " + file.string();
    } else {
      generate = true;
    }
  }
  if (generate) {
    pairs = generate_pairs(traj, gt, subsampled ? frames : std::vector<std::uint32_t>{}, source.original_index);
    inf.origin = "generated (SSC rule, " + std::to_string(gt.negatives_per_positive) + " negatives/positive, seed " +
                 std::to_string(gt.seed) + ")";
  }
  inf.before = count_pairs(pairs);
  pairs = apply_time_rule(pairs, traj, gt, &inf.dropped);
  inf.after = count_pairs(pairs);
  if (info) *info = inf;
  return pairs;
}

}  // namespace dsc::eval
