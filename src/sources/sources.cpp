// The sources every tool opens: KITTI-layout folders, the simulator along a real trajectory,
// concatenation; the shared and built-in data folders.
#include "dsc/sources.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <limits>
#include <type_traits>

#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/resources.hpp"
#include "dsc/io.hpp"
#include "recording.hpp"
#ifdef DSC_HAVE_SIM
#include "dsc/sim/demo_trajectory.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/sim/revisit_pass.hpp"
#include "dsc/sim/simulated_sequence.hpp"
#endif

namespace dsc::sources {

namespace detail {
std::string id_hash(const std::string& text) { return hex16(fnv1a(text)); }
}  // namespace detail
using detail::id_hash;

#ifdef DSC_HAVE_SIM
namespace {
// The points and, where the scan has them, its labels (the simulator's classes), so a change of
// either changes the source id that keys descriptor caches.
std::string hash_cloud(const PointCloud& c) {
  std::string bytes(reinterpret_cast<const char*>(c.points.data()), c.points.size() * sizeof(Point));
  bytes.append(reinterpret_cast<const char*>(c.labels.data()), c.labels.size() * sizeof(std::uint16_t));
  return id_hash(bytes);
}
}  // namespace
#endif

std::filesystem::path default_shared_data() { return data_dir(); }

std::filesystem::path builtin_data() { return shipped_data_dir(); }

OpenedSource open_kitti(const std::filesystem::path& dir, bool allow_sparse) {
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
  // SemanticKITTI labels next to the scans (KittiSequence::frame reads them) are part of what
  // the source yields: a folder that gains labels/ is another source for a semantic method.
  const auto first_label = seq->size() > 0 ? seq->label_path(0) : std::filesystem::path();
  std::error_code label_ec;
  const bool labelled = !first_label.empty() && std::filesystem::is_regular_file(first_label, label_ec);
  if (labelled) identity += "|labels " + std::to_string(std::filesystem::file_size(first_label, label_ec));
  if (seq->sparse()) {
    for (std::size_t i = 0; i < seq->size(); ++i) {
      o.original_index.push_back(seq->frame_index(i));
      identity += "," + std::to_string(seq->frame_index(i));
    }
  }
  o.id = "kitti-" + o.label + "-" + id_hash(identity);
  o.info.kind = "kitti";
  o.info.path = dir;
  o.info.fields = {"x:float32", "y:float32", "z:float32", "intensity:float32"};
  if (labelled) o.info.fields.push_back("label:uint32");
  if (seq->trajectory().size() > 0) o.info.poses = (seq->dir() / "poses.txt").string();
  if (seq->trajectory().has_times() && seq->trajectory().size() > 0) o.info.times = (seq->dir() / "times.txt").string();
  o.source = std::move(seq);
  return o;
}

std::optional<std::vector<Eigen::Matrix4d>> rendered_lidar_poses(const FrameSource& source, std::size_t n) {
#ifdef DSC_HAVE_SIM
  if (const auto* concat = dynamic_cast<const ConcatSource*>(&source); concat && concat->offset_m() == 0.0) {
    // Parts in one frame (a revisit drive): each part's own rendered poses, end to end.
    std::vector<Eigen::Matrix4d> out;
    for (std::size_t k = 0; k < concat->parts() && out.size() < n; ++k) {
      const auto part = rendered_lidar_poses(concat->part(k), std::min(n - out.size(), concat->part(k).size()));
      if (!part) return std::nullopt;
      out.insert(out.end(), part->begin(), part->end());
    }
    return out;
  }
  const auto* sim = dynamic_cast<const sim::SimulatedSequence*>(&source);
  if (!sim) return std::nullopt;
  std::vector<Eigen::Matrix4d> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(sim->rendered_lidar_pose(i));
  return out;
#else
  (void)source;
  (void)n;
  return std::nullopt;
#endif
}

#ifdef DSC_HAVE_SIM
namespace {
// The drive `plain`, then its revisit pass in the same world (SimSourceOptions::revisit).
OpenedSource revisit_drive(OpenedSource plain, const SimSourceOptions& options) {
  const auto sim = std::dynamic_pointer_cast<const sim::SimulatedSequence>(plain.source);
  sim::RevisitPassConfig rc;
  rc.lateral_amplitude_m = options.revisit_lateral_m;
  rc.yaw_jitter_deg = options.revisit_yaw_deg;
  rc.reverse_fraction = options.revisit_reverse;
  rc.validate();
  const std::string sensor = options.revisit_sensor.empty() ? options.sensor : options.revisit_sensor;
  // Another LiDAR rides at the first one's height: the world's road lies that far below it.
  sim::SensorConfig second = sim::SensorConfig::preset(sensor);
  second.mount_height = sim->raycaster().sensor().mount_height;
  auto pass = std::make_shared<sim::SimulatedSequence>(sim->world_ptr(),
                                                       sim::revisit_pass(sim->trajectory(), rc, options.seed),
                                                       std::move(second), options.seed, sim->name() + "-revisit");
  OpenedSource o = plain;
  o.label = plain.label + "+revisit";
  o.id = plain.id + "-revisit-" + sensor + "-" + id_hash(rc.describe()).substr(0, 8);
  o.source = std::make_shared<ConcatSource>(std::vector<std::shared_ptr<const FrameSource>>{sim, pass},
                                            sim->name() + "+revisit", 0.0, 0.0);
  return o;
}
}  // namespace
#endif

OpenedSource open_simulated(const std::string& sequence, const SimSourceOptions& options) {
#ifdef DSC_HAVE_SIM
  auto dir = options.root / sequence;
  if (!std::filesystem::exists(dir / "poses.txt")) {
    const auto shipped = builtin_data();
    const auto builtin = shipped / sequence;
    if (!std::filesystem::exists(builtin / "poses.txt"))
      throw file_error((dir / "poses.txt").string(),
                       "no trajectory to simulate along (see --sim-root; " +
                           (shipped.empty() ? data_search_description() : "the built-in ones are in " + shipped.string()) +
                           ")");
    dir = builtin;
  }
  if (options.world_profile != "kitti" && options.world_profile != "none" && options.world_profile != "random")
    throw Error("world profile must be kitti, none or random, not '" + options.world_profile + "'");
  sim::WorldProfile profile;  // none: no changes
  if (options.world_profile == "random") profile = sim::randomized_world_profile(options.seed, sequence);
  if (options.world_profile == "kitti") profile = sim::kitti_profile_of(sequence);
  for (const auto& change : options.world_changes) profile.changes.push_back(change);
  Trajectory traj = io::read_trajectory(dir);
  if (options.frames) {
    const std::size_t first = options.frames->first;
    const std::size_t last = options.frames->second == std::numeric_limits<std::size_t>::max() ? traj.size()
                                                                                               : options.frames->second;
    if (first >= last || last > traj.size())
      throw Error("simulated sequence " + sequence + ": frames " + std::to_string(first) + ":" + std::to_string(last) +
                  " (last exclusive) outside its " + std::to_string(traj.size()) + " frames");
    const auto cut = [&](auto& v) {
      if (v.size() == traj.camera_poses.size())
        v = std::vector<typename std::decay_t<decltype(v)>::value_type>(v.begin() + std::ptrdiff_t(first),
                                                                         v.begin() + std::ptrdiff_t(last));
    };
    cut(traj.times);
    cut(traj.camera_poses);
  }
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
         (summary.empty() ? "" : "-w" + id_hash(summary).substr(0, 8));
  if (options.frames)
    o.id += "-f" + std::to_string(options.frames->first) + "-" + std::to_string(sim->size() + options.frames->first);
  o.info.kind = "simulator";
  o.info.path = dir;
  o.info.poses = (dir / "poses.txt").string();
  o.info.times = (dir / "times.txt").string();
  o.source = std::move(sim);
  if (options.revisit) return revisit_drive(std::move(o), options);
  return o;
#else
  (void)options;
  throw Error("the simulator (src/sim) is not in this build; cannot simulate sequence " + sequence);
#endif
}

ConcatSource::ConcatSource(std::vector<std::shared_ptr<const FrameSource>> parts, std::string name, double offset_m,
                           double offset_s)
    : parts_(std::move(parts)), name_(std::move(name)), offset_m_(offset_m) {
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
  o.id = "concat-" + id_hash(ids);
  return o;
}

}  // namespace dsc::sources
