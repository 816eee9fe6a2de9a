#include "cli.hpp"

#include <unistd.h>

#include <cstdio>
#include <stdexcept>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"

namespace dsc::cli {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

ProgressBar::ProgressBar(std::string label)
    : label_(std::move(label)), start_(std::chrono::steady_clock::now()), last_(start_),
      tty_(::isatty(STDERR_FILENO) != 0) {}

void ProgressBar::operator()(std::size_t done, std::size_t total, const std::string& status) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int percent = total ? static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total)) : 0;
  if (tty_) {
    if (done != total && now - last_ < std::chrono::milliseconds(100)) return;
  } else {
    // Not a terminal (CI logs): a line every 10 %.
    if (done != total && percent / 10 == last_percent_ / 10) return;
  }
  last_ = now;
  last_percent_ = percent;
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0 && total >= done ? static_cast<double>(total - done) / rate : 0.0;
  constexpr int kWidth = 30;
  const int filled = total ? static_cast<int>(kWidth * static_cast<double>(done) / static_cast<double>(total)) : 0;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "%s%s [%s] %3d%% %zu/%zu %.1f/s eta %.0fs %s%s", tty_ ? "\r" : "", label_.c_str(),
               bar.c_str(), percent, done, total, rate, eta, status.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
  drawn_ = true;
}

ProgressFn ProgressBar::fn() {
  return [this](std::size_t d, std::size_t t, const std::string& s) { (*this)(d, t, s); };
}

void ProgressBar::finish() {
  if (drawn_ && tty_) std::fputc('\n', stderr);
  drawn_ = false;
}

void add_sim_options(CLI::App& sub, SimArgs& a) {
  sub.add_option("--sim-root", a.root, "folder of NN/poses.txt,times.txt,calib.txt (default: $DSC_DATA/kitti/sequences, else the "
                 "KITTI 00-10 ground truth shipped in share/dsc/data)");
  sub.add_option("--sim-seed", a.seed, "world + sensor noise seed of the simulator")->capture_default_str();
  add_sensor_option(sub, a.sensor);
  sub.add_option("--world-profile", a.world_profile,
                 "kitti: per-sequence calibrated worlds (docs/simulator.md); none: the default world; "
                 "random: knobs drawn from the seed and sequence (training's domain randomisation)")
      ->check(CLI::IsMember({"kitti", "none", "random"}))
      ->capture_default_str();
  sub.add_option("--sim-frames", a.frames, "simulate only frames A:B of the trajectory (B exclusive, as dsc simulate --frames)");
  sub.add_option("--revisit-lateral", a.revisit_lateral,
                 "a revisit drive: the drive, then a second pass along it up to this many metres to the side, in "
                 "the same world with every parked car redrawn (docs/loop_closure.md)");
  sub.add_option("--revisit-yaw", a.revisit_yaw, "revisit drive: degrees of yaw jitter of the second pass (default 3)");
  sub.add_option("--revisit-reverse", a.revisit_reverse,
                 "revisit drive: share of the second pass's ~200 m stretches driven the other way (default 0.25)");
  sub.add_option("--revisit-sensor", a.revisit_sensor, "revisit drive: the second pass's sensor (default: --sensor's)");
  sub.add_option("--road-half-width", a.road_half_width,
                 "metres from the driven path to the kerb (default 5.5; a revisit drive far to the side needs more)");
}

void add_sensor_option(CLI::App& sub, std::string& sensor) {
  sub.add_option("--sensor", sensor, "simulated sensor preset: hdl64e, vlp16, os1-64, random:SEED")->capture_default_str();
  sub.add_option("--sim-sensor", sensor, "same as --sensor")->group("");  // the older spelling, hidden
}

RegistrationConfig::Algorithm registration_algorithm(const std::string& name, const std::string& command) {
  if (name == "gicp") return RegistrationConfig::Algorithm::GeneralizedIcp;
  if (name == "point-to-plane") return RegistrationConfig::Algorithm::PointToPlane;
  throw dsc::Error(command + ": --registration is gicp or point-to-plane, not '" + name + "'");
}

MethodPtr loop_yaw_method(const std::string& method) {
  const bool own_yaw = method == "sc" || method == "isc" || method == "iris" || method.rfind("dsc", 0) == 0;
  return own_yaw ? nullptr : std::make_shared<ScanContext>();
}

Database load_map(const std::string& path, const MapOrigin& origin) {
  Database map = Database::load(path);
  if (const std::string w = check_map_origin(map.origin(), origin, path); !w.empty())
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  return map;
}

std::pair<std::size_t, std::size_t> parse_frame_range(const std::string& text, std::size_t n, const std::string& flag) {
  const auto bad = [&] { return dsc::Error(flag + " is A:B (frame numbers, B exclusive), not '" + text + "'"); };
  const auto number = [&](const std::string& t, std::size_t open) {
    if (t.empty()) return open;
    if (!std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; })) throw bad();
    try {
      return std::size_t(std::stoull(t));
    } catch (const std::exception&) {
      throw bad();
    }
  };
  if (text.empty()) throw bad();
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    const std::size_t a = number(text, 0);
    if (a == std::numeric_limits<std::size_t>::max()) throw bad();
    return {a, a + 1};
  }
  const std::size_t a = number(text.substr(0, colon), 0), b = number(text.substr(colon + 1), n);
  if (a >= b) throw bad();
  return {a, b};
}

sources::SimSourceOptions sim_source_options(const SimArgs& a) {
  sources::SimSourceOptions so;
  so.root = a.root.empty() ? sources::default_shared_data() / "kitti" / "sequences" : std::filesystem::path(a.root);
  so.seed = a.seed;
  so.sensor = a.sensor;
  so.world_profile = a.world_profile;
  if (!a.frames.empty()) {
    const auto [first, end] = parse_frame_range(a.frames, std::numeric_limits<std::size_t>::max(), "--sim-frames");
    so.frames = std::make_pair(first, end);
  }
  const bool revisit = a.revisit_lateral || a.revisit_yaw || a.revisit_reverse || !a.revisit_sensor.empty();
  if (revisit) {
    so.revisit = true;
    so.revisit_lateral_m = a.revisit_lateral.value_or(so.revisit_lateral_m);
    so.revisit_yaw_deg = a.revisit_yaw.value_or(so.revisit_yaw_deg);
    so.revisit_reverse = a.revisit_reverse.value_or(so.revisit_reverse);
    so.revisit_sensor = a.revisit_sensor;
  }
  if (a.road_half_width) {
    if (!(*a.road_half_width > 0.0) || !(*a.road_half_width <= 100.0))
      throw dsc::Error("--road-half-width must lie in (0, 100] metres");
    so.world_changes.emplace_back("road_half_width", *a.road_half_width);
  }
  return so;
}

void add_input_options(CLI::App& sub, InputArgs& a, bool repeatable) {
  std::string kinds;
  for (const auto& f : sources::input_formats()) kinds += (kinds.empty() ? "" : ", ") + f;
  auto* in = sub.add_option("--input,--sequence", a.paths,
                            std::string("recording: KITTI folder, folder of *.bin/*.pcd/*.ply scans, scan file, ROS 1 .bag, "
                                        "ROS 2 bag (folder or .db3), .mcap, MulRan or NCLT folder") +
                                (repeatable ? "; repeatable" : ""));
  if (!repeatable) in->expected(1);
  sub.add_option("--format", a.options.format, "force the kind of --input: " + kinds + " (default: detected)")
      ->check(CLI::IsMember(sources::input_formats()));
  sub.add_option("--topic", a.options.topic, "bags: the sensor_msgs/PointCloud2 topic (default: the only one)");
  sub.add_option("--poses", a.options.poses, "ground truth for an input without its own (see --poses-format)");
  sub.add_option("--poses-format", a.options.poses_format,
                 "kitti: 12 numbers a line, a pose per frame (LiDAR poses, or camera-0 poses with a calib.txt beside "
                 "the file); tum: 't x y z qx qy qz qw', matched to frames by nearest time")
      ->check(CLI::IsMember({"kitti", "tum"}))
      ->capture_default_str();
  sub.add_flag("--allow-sparse", a.options.allow_sparse,
               "KITTI folders: accept a folder holding only some of the scans of poses.txt");
  sub.add_option("--poses-tolerance", a.options.poses_tolerance_s,
                 "tum: seconds within which a frame's nearest pose must lie")
      ->capture_default_str();
  // A size limit given in MiB: `field` in bytes, 1 MiB to `max_mib`.
  const auto mib_option = [&sub](const char* name, std::uint64_t& field, const std::string& help, std::uint64_t max_mib) {
    sub.add_option_function<std::uint64_t>(
           name, [&field](std::uint64_t mib) { field = mib << 20; }, help + " (default: " + std::to_string(field >> 20) + ")")
        ->check(CLI::Range(std::uint64_t{1}, max_mib));
  };
  mib_option("--max-chunk-mib", a.options.max_chunk_bytes,
             "bags (ROS 1, MCAP): the most uncompressed MiB a chunk may declare, ROS 2 bags compressed by message: a "
             "message; larger ones are refused",
             std::uint64_t{1} << 20);
  mib_option("--max-file-mib", a.options.max_file_bytes,
             "ROS 2 bags compressed by file (zstd): the most MiB one storage file may decompress to, in a temporary "
             "file under TMPDIR",
             std::uint64_t{1} << 30);
}

std::vector<sources::OpenedSource> open_inputs(const InputArgs& a) {
  std::vector<sources::OpenedSource> out;
  for (const auto& p : a.paths) out.push_back(sources::open_input(p, a.options));
  return out;
}

void add_model_options(CLI::App& sub, ModelArgs& a) {
  sub.add_option("--model", a.model, "DSC model file (default: $DSC_MODEL, else the shipped share/dsc/models/dsc-default.dscm)");
  sub.add_option("--pointnetvlad-model", a.pointnetvlad_model,
                 "PointNetVLAD model file (default: $DSC_POINTNETVLAD_MODEL, else the shipped "
                 "share/dsc/models/pointnetvlad.dscm)");
  sub.add_option("--random-init", a.random_init, "DSC with random weights from SEED (untrained: pipeline tests)");
}

MethodOptions method_options(const ModelArgs& a) {
  MethodOptions mo;
  mo.model = a.model;
  mo.pointnetvlad_model = a.pointnetvlad_model;
  mo.random_init_seed = a.random_init;
  return mo;
}

}  // namespace dsc::cli
