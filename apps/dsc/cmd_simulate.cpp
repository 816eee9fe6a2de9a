// `dsc simulate`: render a trajectory through the procedural world into a KITTI-layout folder.
#include <chrono>
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/simulator.hpp"

namespace {

// "A:B" (B exclusive; either side may be empty) -> [first, last).
std::pair<std::size_t, std::size_t> parse_range(const std::string& s, std::size_t n) {
  if (s.empty()) return {0, n};
  const auto colon = s.find(':');
  try {
    if (colon == std::string::npos) {
      const std::size_t a = std::stoul(s);
      return {a, a + 1};
    }
    const std::string a = s.substr(0, colon), b = s.substr(colon + 1);
    return {a.empty() ? 0 : std::stoul(a), b.empty() ? n : std::stoul(b)};
  } catch (const std::exception&) {
    throw dsc::Error("--frames: expected A:B, got '" + s + "'");
  }
}

}  // namespace

namespace {

std::function<int()> setup_simulate(CLI::App& sub) {
  struct Opts {
    std::string sequence, poses, times, calib, frames, out, sensor = "hdl64e";
    std::uint64_t seed = 1;
    int threads = 2;
    bool demo = false, city = false;
    // Defaults are the library's (WorldConfig), never restated here.
    double variety = dsc::sim::WorldConfig{}.variety, occupancy = dsc::sim::WorldConfig{}.parked_occupancy,
           trees = dsc::sim::WorldConfig{}.tree_density;
  };
  auto o = std::make_shared<Opts>();
  sub.add_option("--sequence", o->sequence, "KITTI sequence folder with poses.txt, times.txt, calib.txt");
  sub.add_option("--poses", o->poses, "poses.txt (instead of --sequence)");
  sub.add_option("--times", o->times, "times.txt (instead of --sequence)");
  sub.add_option("--calib", o->calib, "calib.txt with the Tr: line (default identity)");
  sub.add_option("--frames", o->frames, "frames A:B to render (B exclusive; default all)");
  sub.add_option("--seed", o->seed, "world and noise seed")->capture_default_str();
  sub.add_option("--sensor", o->sensor, "hdl64e, vlp16 or os1-64")->capture_default_str();
  sub.add_option("--threads", o->threads, "render threads")->capture_default_str();
  sub.add_option("--variety", o->variety, "world catalogue size (lower = more alike streets)")->capture_default_str();
  sub.add_option("--parked-occupancy", o->occupancy, "chance a parking slot is occupied")->capture_default_str();
  sub.add_option("--tree-density", o->trees, "multiplier of all tree probabilities")->capture_default_str();
  sub.add_option("--out", o->out, "output folder (KITTI layout)")->required();
  sub.add_flag("--make-demo-trajectory", o->demo,
               "write the procedural demo drive (poses.txt, times.txt, calib.txt) to --out and stop");
  sub.add_flag("--make-city-trajectory", o->city,
               "write a procedural city drive from --seed (random walk over a street grid; data/val-city) to --out "
               "and stop");
  return [o] {
    namespace fs = std::filesystem;
    if (o->demo && o->city) throw dsc::Error("simulate: --make-demo-trajectory or --make-city-trajectory, not both");
    if (o->demo || o->city) {
      const dsc::Trajectory t =
          o->demo ? dsc::sim::make_demo_trajectory() : dsc::sim::make_city_trajectory({}, o->seed);
      fs::create_directories(o->out);
      dsc::io::write_poses(fs::path(o->out) / "poses.txt", t.camera_poses);
      dsc::io::write_times(fs::path(o->out) / "times.txt", t.times);
      dsc::io::write_calib_tr(fs::path(o->out) / "calib.txt", t.Tr);
      std::printf("%s trajectory: %zu frames, %.1f s -> %s\n", o->demo ? "demo" : "city", t.size(), t.times.back(),
                  o->out.c_str());
      return 0;
    }
    dsc::Trajectory traj;
    if (!o->sequence.empty()) {
      traj = dsc::io::read_trajectory(o->sequence);
    } else if (!o->poses.empty() && !o->times.empty()) {
      traj.camera_poses = dsc::io::read_poses(o->poses);
      traj.times = dsc::io::read_times(o->times);
      if (!o->calib.empty()) traj.Tr = dsc::io::read_calib_tr(o->calib);
      if (traj.times.size() != traj.camera_poses.size())
        throw dsc::Error(o->times + ": " + std::to_string(traj.times.size()) + " times but " + o->poses + " has " +
                         std::to_string(traj.camera_poses.size()) + " poses");
    } else {
      throw dsc::Error("simulate: give --sequence DIR or --poses and --times");
    }
    dsc::sim::WorldConfig world;
    world.variety = static_cast<int>(o->variety);
    world.parked_occupancy = o->occupancy;
    world.tree_density = o->trees;
    const std::string name = fs::path(o->sequence.empty() ? o->poses : o->sequence).filename().string();
    const dsc::sim::SimulatedSequence seq(std::move(traj), world, dsc::sim::SensorConfig::preset(o->sensor), o->seed,
                                          "sim-" + name);
    const auto [first, last] = parse_range(o->frames, seq.size());
    dsc::cli::ProgressBar bar("simulate");
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t points = dsc::sim::write_kitti_sequence(seq, first, last, o->out, o->threads, bar.fn());
    bar.finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto st = seq.raycaster().stats();
    std::printf("%zu frames, %.0f points/frame, %.1f frames/s (%d threads), %zu tiles built (%.2f s) -> %s\n",
                last - first, static_cast<double>(points) / static_cast<double>(last - first),
                static_cast<double>(last - first) / secs, o->threads, st.tiles_built, st.tile_build_seconds,
                o->out.c_str());
    return 0;
  };
}

}  // namespace

DSC_COMMAND("simulate", "Render LiDAR scans of a trajectory through a procedural world (KITTI layout)", setup_simulate);
