// `dsc loop`: online loop closure. Streams a recording (--input: KITTI folder, folder of scans,
// ROS 1 / ROS 2 / MCAP bag, MulRan, NCLT; dsc/sources.hpp) or the simulator through a
// method's describe() and the place database: each frame queries the frames older than
// --exclude-seconds, then joins the map. Loop closures go out as CSV
//   query_frame,match_frame,distance[,yaw_deg]
// (yaw where the method estimates it: Scan Context's column shift), progress on stderr, and,
// where the source has poses, the precision / recall of what was reported.
//
// Semantics are those of a strictly sequential online run; only describe() runs ahead on worker
// threads (the database never sees a frame before its turn).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "cli.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/database.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/error.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/sources.hpp"

namespace {

namespace ds = dsc::sources;

constexpr double kDegPerRad = 57.29577951308232;

struct LoopArgs {
  dsc::cli::InputArgs input;
  std::string sim;
  dsc::cli::SimArgs simulator;
  std::string method = "dsc";
  dsc::cli::ModelArgs network;
  double threshold = std::numeric_limits<double>::infinity();
  double exclude_seconds = 30.0;
  double positive_distance = 3.0;
  std::string out;
  std::string save_db, load_db;
  std::optional<std::int64_t> frame_offset;
  std::optional<double> time_offset;
  std::size_t max_frames = 0;
  int threads = 2;
};

int run_loop(const LoopArgs& a) {
  // The source.
  ds::OpenedSource src;
  if (!a.input.paths.empty() && !a.sim.empty()) throw dsc::Error("loop: give --input or --sim, not both");
  if (!a.input.paths.empty()) {
    src = dsc::cli::open_inputs(a.input).front();
  } else if (!a.sim.empty()) {
    const ds::SimSourceOptions so = dsc::cli::sim_source_options(a.simulator);
    std::fprintf(stderr, "building the simulated world along %s ...\n", a.sim.c_str());
    src = ds::open_simulated(a.sim, so);
  } else {
    throw dsc::Error("loop: nothing to stream: give --input PATH or --sim NN");
  }
  const dsc::FrameSource& source = *src.source;
  const dsc::Trajectory& traj = source.trajectory();
  const std::size_t n = a.max_frames ? std::min(a.max_frames, source.size()) : source.size();
  const bool have_times = traj.times.size() >= n;
  const bool have_poses = traj.size() >= n && n > 0;
  if (!have_times) {
    std::fprintf(stderr, "loop: no timestamps: frames are taken 0.1 s apart (10 Hz) for the exclusion window\n");
  }

  const dsc::MethodOptions mo = dsc::cli::method_options(a.network);
  const dsc::MethodPtr method = dsc::make_method(a.method, mo);
  std::fprintf(stderr, "method %s (%s); exclusion %.1f s; threshold %s\n", a.method.c_str(),
               dsc::method_origin(a.method, mo).c_str(), a.exclude_seconds,
               std::isfinite(a.threshold) ? std::to_string(a.threshold).c_str() : "none (best match of every frame)");

  // The map: loaded (continued) or empty until the first key tells its dimension.
  dsc::LoopClosureConfig lc_config;
  lc_config.exclude_seconds = a.exclude_seconds;
  lc_config.threshold = a.threshold;
  lc_config.positive_distance_m = a.positive_distance;
  std::optional<dsc::Database> map;
  if (!a.load_db.empty()) map = dsc::Database::load(a.load_db);
  dsc::LoopClosure lc(method, lc_config, std::move(map));
  std::int64_t frame_offset = a.frame_offset.value_or(0);
  double time_offset = a.time_offset.value_or(0.0);
  if (!a.load_db.empty()) {
    // New frames continue the map: ids after the last one, times starting --exclude-seconds
    // after the last stored time (so every stored frame is a candidate from the first frame).
    if (!a.frame_offset) frame_offset = lc.last_frame().value_or(-1) + 1;
    if (!a.time_offset && lc.last_time()) {
      const double t0 = have_times ? traj.times[0] : 0.0;
      time_offset = *lc.last_time() + a.exclude_seconds + 1e-3 - t0;
    }
    std::fprintf(stderr, "loaded %zu entries from %s; new frames get ids from %lld, times shifted by %.3f s\n",
                 lc.database().size(), a.load_db.c_str(), static_cast<long long>(frame_offset), time_offset);
  }

  // Output.
  std::string csv;
  const bool to_stdout = a.out.empty();
  auto emit = [&](const std::string& line) {
    if (to_stdout) {
      std::fputs(line.c_str(), stdout);
      std::fflush(stdout);
    } else {
      csv += line;
    }
  };
  bool header_done = false, with_yaw = false;

  // describe() runs ahead on worker threads, in windows; the database part is sequential.
  const std::size_t threads = std::size_t(std::max(1, a.threads));
  const std::size_t window = threads * 4;
  std::vector<dsc::Descriptor> desc(window);
  dsc::cli::ProgressBar bar("loop " + source.name());
  const auto start = std::chrono::steady_clock::now();
  std::size_t loops = 0;
  for (std::size_t w0 = 0; w0 < n; w0 += window) {
    const std::size_t w1 = std::min(n, w0 + window);
    std::atomic<std::size_t> next{w0};
    std::vector<std::thread> pool;
    std::exception_ptr failure;
    std::mutex fail_mutex;
    for (std::size_t t = 0; t < std::min(threads, w1 - w0); ++t) {
      pool.emplace_back([&] {
        try {
          for (std::size_t i = next++; i < w1; i = next++) desc[i - w0] = method->describe(source.frame(i));
        } catch (...) {
          std::lock_guard<std::mutex> lock(fail_mutex);
          failure = std::current_exception();
        }
      });
    }
    for (auto& th : pool) th.join();
    if (failure) std::rethrow_exception(failure);

    for (std::size_t i = w0; i < w1; ++i) {
      dsc::Descriptor& d = desc[i - w0];
      if (!header_done) {
        with_yaw = method->relative_yaw(d, d).has_value();
        emit(with_yaw ? "query_frame,match_frame,distance,yaw_deg\n" : "query_frame,match_frame,distance\n");
        header_done = true;
      }
      const double t = (have_times ? traj.times[i] : 0.1 * double(i)) + time_offset;
      const dsc::FrameId id = frame_offset + std::int64_t(i);
      std::optional<Eigen::Matrix4d> pose;
      if (have_poses) pose = traj.camera_poses[i];
      const auto m = lc.process(std::move(d), id, t, pose);
      if (m && m->reported) {
        std::ostringstream line;
        line.precision(6);
        line << m->query << ',' << m->match << ',' << m->distance;
        if (with_yaw) {
          line << ',';
          if (m->yaw) line << *m->yaw * kDegPerRad;
        }
        line << '\n';
        emit(line.str());
        ++loops;
      }
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char status[96];
    std::snprintf(status, sizeof status, "%.1f frames/s, %zu loops", double(w1) / std::max(secs, 1e-9), loops);
    bar(w1, n, status);
  }
  bar.finish();

  if (!to_stdout) dsc::write_file_atomic(a.out, csv);
  if (!a.save_db.empty() && lc.has_map()) {
    lc.database().save(a.save_db);
    std::fprintf(stderr, "saved %zu entries to %s\n", lc.database().size(), a.save_db.c_str());
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "%zu frames in %.1f s (%.1f frames/s), %zu loop closures reported\n", n, secs,
               double(n) / std::max(secs, 1e-9), loops);
  if (have_poses && !lc.outcomes().empty()) {
    const dsc::LoopSummary s = lc.summary();
    std::fprintf(stderr,
                 "ground truth (a frame's best match is correct if < %.1f m apart in camera x-z; recall is over the "
                 "%zu frames with such a frame >= %.0f s older in the map):\n"
                 "  at the threshold: %zu reported, precision %.3f, recall %.3f\n"
                 "  best F1 over thresholds: %.3f at distance <= %.6g (precision %.3f, recall %.3f)\n",
                 a.positive_distance, s.revisits, a.exclude_seconds, s.reported, s.precision(), s.recall(), s.best_f1,
                 s.best_threshold, s.best_precision, s.best_recall);
  }
  return 0;
}

}  // namespace

DSC_COMMAND("loop", "Online loop closure over a sequence: CSV of query_frame,match_frame,distance[,yaw_deg]",
            [](CLI::App& sub) {
              auto a = std::make_shared<LoopArgs>();
              dsc::cli::add_input_options(sub, a->input);
              sub.add_option("--sim", a->sim, "stream the simulator along this real KITTI trajectory, e.g. 00");
              dsc::cli::add_sim_options(sub, a->simulator);
              sub.add_option("--method", a->method, "dsc, dsc-yawN (N yaw hypotheses), sc, isc, m2dp, iris")->capture_default_str();
              dsc::cli::add_model_options(sub, a->network);
              sub.add_option("--threshold", a->threshold,
                             "report a match when its distance (L2 of keys for dsc; -similarity for re-ranking "
                             "methods) is <= this (default: report every frame's best match)");
              sub.add_option("--exclude-seconds", a->exclude_seconds,
                             "only frames at least this much older than the query are candidates")
                  ->capture_default_str();
              sub.add_option("--positive-distance", a->positive_distance,
                             "metres (camera x-z) below which a match counts as correct in the summary")
                  ->capture_default_str();
              sub.add_option("--out", a->out, "write the CSV here (atomically) instead of stdout");
              sub.add_option("--save-db", a->save_db, "save the map (database file) at the end");
              sub.add_option("--load-db", a->load_db, "continue the map of this database file");
              sub.add_option("--frame-offset", a->frame_offset, "id of the first new frame (default 0, or after --load-db's last)");
              sub.add_option("--time-offset", a->time_offset,
                             "seconds added to the new frames' times (default 0, or after --load-db's last + exclusion)");
              sub.add_option("--max-frames", a->max_frames, "stream only the first N frames");
              sub.add_option("--threads", a->threads, "describe() worker threads")->capture_default_str();
              return [a] { return run_loop(*a); };
            });
