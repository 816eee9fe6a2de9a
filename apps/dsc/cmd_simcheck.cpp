// `dsc simcheck`: how close simulated scans come to real ones at the same KITTI poses.
#include <cstdio>
#include <sstream>
#include <string>

#include "cli.hpp"
#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/simulator.hpp"

namespace {

std::function<int()> setup_simcheck(CLI::App& sub) {
  struct Opts {
    std::string sequence;
    std::string frames;
    std::string png = "simcheck.png";
    std::uint64_t seed = 1;
    std::size_t png_frame = 0;
    bool beams = false;
  };
  auto o = std::make_shared<Opts>();
  sub.add_option("--sequence", o->sequence, "KITTI sequence folder of 00 with real velodyne/*.bin and its poses")
      ->required();
  sub.add_option("--frames", o->frames, "comma-separated frames (default: the real scans of KITTI 00)");
  sub.add_option("--sim-seed", o->seed, "world + sensor noise seed of the simulator (docs/simulator.md's realism "
                                       "numbers: 1)")
      ->capture_default_str();
  sub.add_option("--seed", o->seed, "same as --sim-seed")->group("");  // the older spelling, hidden
  sub.add_option("--png", o->png, "bird's-eye view real vs simulated ('' for none)")->capture_default_str();
  sub.add_flag("--beams", o->beams, "also print points per beam (real vs simulated) of every frame");
  sub.add_option("--png-frame", o->png_frame, "frame shown in the PNG")->capture_default_str();
  return [o] {
    namespace fs = std::filesystem;
    std::vector<std::size_t> frames;
    if (o->frames.empty()) {
      frames = dsc::sim::kitti00_real_frames();
    } else {
      std::stringstream ss(o->frames);
      for (std::string tok; std::getline(ss, tok, ',');) frames.push_back(std::stoul(tok));
    }
    const dsc::sim::SensorConfig sensor = dsc::sim::SensorConfig::hdl64e();
    const dsc::sim::SimulatedSequence seq(dsc::io::read_trajectory(o->sequence), {}, sensor, o->seed, "sim");
    const auto rows = dsc::sim::realism_check(seq, o->sequence, frames);
    std::printf("%6s %8s %8s %6s %6s %6s %6s | %-35s | %-35s\n", "frame", "pts real", "pts sim", "rangeI", "beamI",
                "gnd_r", "gnd_s", "real range share 0-5-10-15-20-45-inf", "sim range share");
    double mr = 0, mb = 0, pr = 0, ps = 0, gr = 0, gs = 0;
    for (const auto& r : rows) {
      auto shares = [](const dsc::sim::ScanStats& s) {
        char b[64];
        std::snprintf(b, sizeof(b), "%.2f %.2f %.2f %.2f %.2f %.2f", s.range_share[0], s.range_share[1],
                      s.range_share[2], s.range_share[3], s.range_share[4], s.range_share[5]);
        return std::string(b);
      };
      std::printf("%6zu %8zu %8zu %6.3f %6.3f %6.3f %6.3f | %-35s | %-35s\n", r.frame, r.real.points, r.sim.points,
                  r.range_intersection, r.beam_intersection, r.real.ground_share, r.sim.ground_share,
                  shares(r.real).c_str(), shares(r.sim).c_str());
      mr += r.range_intersection;
      mb += r.beam_intersection;
      pr += static_cast<double>(r.real.points);
      ps += static_cast<double>(r.sim.points);
      gr += r.real.ground_share;
      gs += r.sim.ground_share;
    }
    if (o->beams) {
      std::printf("\nbeam elev_deg  real/sim points per frame\n");
      for (std::size_t b = 0; b < sensor.elevations_deg.size(); ++b) {
        std::printf("%4zu %7.2f ", b, static_cast<double>(sensor.elevations_deg[b]));
        for (const auto& r : rows) std::printf(" %5zu/%-5zu", r.real.per_beam[b], r.sim.per_beam[b]);
        std::printf("\n");
      }
    }
    const double n = static_cast<double>(rows.size());
    std::printf("%6s %8.0f %8.0f %6.3f %6.3f %6.3f %6.3f\n", "mean", pr / n, ps / n, mr / n, mb / n, gr / n, gs / n);
    if (!o->png.empty() && !rows.empty()) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06zu.bin", o->png_frame);
      const dsc::PointCloud real = dsc::io::read_kitti_bin(fs::path(o->sequence) / "velodyne" / name);
      const dsc::PointCloud sim = seq.frame(o->png_frame);
      dsc::sim::write_bev_png(o->png, {{"real " + std::string(name), &real}, {"simulated", &sim}});
      std::printf("bird's-eye view -> %s\n", o->png.c_str());
    }
    return 0;
  };
}

}  // namespace

DSC_COMMAND("simcheck", "Compare simulated scans with the real KITTI scans at the same poses", setup_simcheck);
