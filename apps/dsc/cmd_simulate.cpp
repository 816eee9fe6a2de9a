// `dsc simulate`: render a trajectory through the procedural world into a KITTI-layout folder.
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli.hpp"
#include "dsc/error.hpp"
#include "dsc/sources.hpp"
#include "dsc/io.hpp"
#include "dsc/sim/kitti_profiles.hpp"
#include "dsc/simulator.hpp"

namespace {

std::function<int()> setup_simulate(CLI::App& sub) {
  struct Opts {
    std::string sim, sequence, poses, times, calib, frames, out;
    dsc::cli::SimArgs simulator;  // eval's defaults: seed 0, hdl64e, the KITTI world profiles
    std::optional<std::uint64_t> legacy_seed;
    std::uint64_t trajectory_seed = 1;
    int threads = 2;
    bool demo = false, city = false;
    std::optional<double> variety, occupancy, trees;  // on top of the world profile
  };
  auto o = std::make_shared<Opts>();
  sub.add_option("--sim", o->sim,
                 "trajectory NN under --sim-root (or a built-in one: demo, val-city), rendered exactly as "
                 "`dsc eval --sim NN` scores it");
  sub.add_option("--sequence", o->sequence, "KITTI sequence folder with poses.txt, times.txt, calib.txt");
  sub.add_option("--poses", o->poses, "poses.txt (instead of --sequence)");
  sub.add_option("--times", o->times, "times.txt (instead of --sequence)");
  sub.add_option("--calib", o->calib, "calib.txt with the Tr: line (default identity)");
  sub.add_option("--frames", o->frames, "frames A:B to render (B exclusive; default all)");
  dsc::cli::add_sim_options(sub, o->simulator);
  sub.add_option("--seed", o->legacy_seed, "same as --sim-seed")->group("");  // the older spelling, hidden
  sub.add_option("--threads", o->threads, "render threads")->capture_default_str();
  sub.add_option("--variety", o->variety, "world catalogue size (lower = more alike streets; default: the world's)");
  sub.add_option("--parked-occupancy", o->occupancy, "chance a parking slot is occupied (default: the world's)");
  sub.add_option("--tree-density", o->trees, "multiplier of all tree probabilities (default: the world's)");
  sub.add_option("--out", o->out,
                 "output folder (KITTI layout): velodyne/, labels/, poses.txt (the poses the scans were rendered "
                 "at: the road's height, pitch and roll), poses_kitti.txt (the input trajectory's), times.txt, "
                 "calib.txt")
      ->required();
  sub.add_flag("--make-demo-trajectory", o->demo,
               "write the procedural demo drive (poses.txt, times.txt, calib.txt) to --out and stop");
  sub.add_flag("--make-city-trajectory", o->city,
               "write a procedural city drive from --trajectory-seed (random walk over a street grid; data/val-city "
               "is seed 1) to --out and stop");
  auto* trajectory_seed = sub.add_option("--trajectory-seed", o->trajectory_seed,
                                         "seed of --make-city-trajectory")->capture_default_str();
  return [o, trajectory_seed] {
    namespace fs = std::filesystem;
    if (o->legacy_seed) o->simulator.seed = *o->legacy_seed;
    if (o->demo && o->city) throw dsc::Error("simulate: --make-demo-trajectory or --make-city-trajectory, not both");
    if (o->demo || o->city) {
      // The older `--make-city-trajectory --seed N` still names the trajectory's seed.
      const std::uint64_t tseed = trajectory_seed->count() == 0 && o->legacy_seed ? *o->legacy_seed : o->trajectory_seed;
      const dsc::Trajectory t = o->demo ? dsc::sim::make_demo_trajectory() : dsc::sim::make_city_trajectory({}, tseed);
      fs::create_directories(o->out);
      dsc::io::write_poses(fs::path(o->out) / "poses.txt", t.camera_poses);
      dsc::io::write_times(fs::path(o->out) / "times.txt", t.times);
      dsc::io::write_calib_tr(fs::path(o->out) / "calib.txt", t.Tr);
      std::printf("%s trajectory: %zu frames, %.1f s -> %s\n", o->demo ? "demo" : "city", t.size(), t.times.back(),
                  o->out.c_str());
      return 0;
    }
    dsc::sources::SimSourceOptions so = dsc::cli::sim_source_options(o->simulator);
    if (o->variety) so.world_changes.emplace_back("variety", *o->variety);
    if (o->occupancy) so.world_changes.emplace_back("parked_occupancy", *o->occupancy);
    if (o->trees) so.world_changes.emplace_back("tree_density", *o->trees);
    std::shared_ptr<const dsc::sim::SimulatedSequence> seq;
    std::string what;
    if (!o->sim.empty() || !o->sequence.empty()) {
      if (!o->sim.empty() && !o->sequence.empty()) throw dsc::Error("simulate: --sim or --sequence, not both");
      // A folder is simulated as `dsc eval --sim NAME --sim-root PARENT` would: the same world
      // profile (by the folder's name), seed and sensor, hence the same frames.
      std::string name = o->sim;
      if (!o->sequence.empty()) {
        const fs::path dir = fs::path(o->sequence).lexically_normal();
        const fs::path folder = dir.filename().empty() ? dir.parent_path() : dir;
        name = folder.filename().string();
        so.root = folder.parent_path().empty() ? fs::path(".") : folder.parent_path();
      }
      const dsc::sources::OpenedSource opened = dsc::sources::open_simulated(name, so);
      seq = std::dynamic_pointer_cast<const dsc::sim::SimulatedSequence>(opened.source);
      what = name + ", world profile " + o->simulator.world_profile;
    } else if (!o->poses.empty() && !o->times.empty()) {
      dsc::Trajectory traj;
      traj.camera_poses = dsc::io::read_poses(o->poses);
      traj.times = dsc::io::read_times(o->times);
      if (!o->calib.empty()) traj.Tr = dsc::io::read_calib_tr(o->calib);
      if (traj.times.size() != traj.camera_poses.size())
        throw dsc::Error(o->times + ": " + std::to_string(traj.times.size()) + " times but " + o->poses + " has " +
                         std::to_string(traj.camera_poses.size()) + " poses");
      dsc::sim::WorldProfile profile;  // a bare trajectory has no per-sequence profile
      profile.changes = so.world_changes;
      seq = std::make_shared<const dsc::sim::SimulatedSequence>(
          std::move(traj), dsc::sim::apply_world_profile(profile), dsc::sim::SensorConfig::preset(so.sensor), so.seed,
          "sim-" + fs::path(o->poses).filename().string());
      what = o->poses + ", default world";
    } else {
      throw dsc::Error("simulate: give --sim NN, --sequence DIR, or --poses and --times");
    }
    if (!seq) throw dsc::Error("simulate: " + what + " is not a simulated sequence");
    std::fprintf(stderr, "simulating %s, seed %llu, sensor %s\n", what.c_str(),
                 static_cast<unsigned long long>(so.seed), so.sensor.c_str());
    const auto [first, last] =
        o->frames.empty() ? std::pair<std::size_t, std::size_t>{0, seq->size()}
                          : dsc::cli::parse_frame_range(o->frames, seq->size(), "--frames");
    if (last > seq->size())
      throw dsc::Error("--frames " + o->frames + ": the trajectory has " + std::to_string(seq->size()) + " frames");
    dsc::cli::ProgressBar bar("simulate");
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t points = dsc::sim::write_kitti_sequence(*seq, first, last, o->out, o->threads, bar.fn());
    bar.finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto st = seq->raycaster().stats();
    std::printf("%zu frames, %.0f points/frame, %.1f frames/s (%d threads), %zu tiles built (%.2f s) -> %s\n",
                last - first, static_cast<double>(points) / static_cast<double>(last - first),
                static_cast<double>(last - first) / secs, o->threads, st.tiles_built, st.tile_build_seconds,
                o->out.c_str());
    return 0;
  };
}

}  // namespace

DSC_COMMAND("simulate", "Render LiDAR scans of a trajectory through a procedural world (KITTI layout)", setup_simulate);
