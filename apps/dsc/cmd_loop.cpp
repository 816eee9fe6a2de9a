// `dsc loop`: online loop closure. Streams a recording (--input: KITTI folder, folder of scans,
// ROS 1 / ROS 2 / MCAP bag, MulRan, NCLT; dsc/sources.hpp) or the simulator through a
// method's describe() and the place database: each frame queries the frames older than
// --exclude-seconds, then joins the map. By default every candidate within the method's gate
// (Method::loop_threshold; --threshold) is verified by registering the two scans
// (dsc/registration.hpp); verified loops go out as CSV
//   query_frame,match_frame,distance,yaw_deg,x,y,z,qx,qy,qz,qw,fitness,rmse,query_time,match_time,i00..i55
// (the query scan's pose in the match scan's LiDAR frame, its 6x6 information upper triangle);
// with --no-verify as before: query_frame,match_frame,distance[,yaw_deg]. From the odometry
// (--odometry, --simulate-drift, or the sequence's poses) and the loops it builds a pose graph
// (--g2o), optimises it (--optimize, Ceres) and writes the trajectory (--out-trajectory, --plot).
// Progress on stderr and, where the source has poses, the precision / recall of what was
// reported, pose errors of the loops and the trajectory error.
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
#include <utility>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "cli.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/database.hpp"
#include "dsc/error.hpp"
#include "dsc/files.hpp"
#include "dsc/eval/plot.hpp"
#include "dsc/io.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/loop_pipeline.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/pose_graph.hpp"
#include "dsc/sources.hpp"

namespace {

namespace ds = dsc::sources;


struct LoopArgs {
  dsc::cli::InputArgs input;
  std::string sim;
  dsc::cli::SimArgs simulator;
  std::string method = "dsc";
  dsc::cli::ModelArgs network;
  std::optional<double> threshold;  // default: the method's verification gate, with verification
  double exclude_seconds = 30.0;
  double positive_distance = 3.0;
  std::string out;
  std::string save_db, load_db;
  std::optional<std::int64_t> frame_offset;
  std::optional<double> time_offset;
  std::size_t max_frames = 0;
  std::size_t stride = 1;
  int threads = 2;
  int verify_threads = 1;
  // Verification and the pose graph.
  bool no_verify = false;
  bool global_registration = false;
  int verify_candidates = 3;
  std::optional<int> track_frames;
  std::optional<double> consistency_seconds;
  bool no_track_prediction = false;
  std::string registration = "point-to-plane";
  std::string odometry, odometry_format = "kitti";
  std::optional<std::uint64_t> simulate_drift;
  std::string g2o, out_trajectory, out_odometry, plot;
  bool optimize = false;
  std::optional<double> odometry_sigma_t, odometry_sigma_r;
  std::optional<double> min_fitness, max_rmse, min_constraint, min_coarse_fitness, max_offset, min_search_score,
      min_initial_fitness, min_check_fitness, coarse_voxel_size;
  std::string registrations_out, relocalised, frames_out;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}


// The numbers of the command line, before anything is opened.
void check_loop_args(const LoopArgs& a) {
  if (!(a.exclude_seconds >= 0.0) || !std::isfinite(a.exclude_seconds))
    throw dsc::Error("loop: --exclude-seconds must be a finite number >= 0");
  if (!(a.positive_distance > 0.0) || !std::isfinite(a.positive_distance))
    throw dsc::Error("loop: --positive-distance must be a finite number > 0");
  if (a.threshold && std::isnan(*a.threshold)) throw dsc::Error("loop: --threshold is NaN");
  if (a.frame_offset && (*a.frame_offset < 0 || *a.frame_offset > (std::int64_t{1} << 62)))
    throw dsc::Error("loop: --frame-offset must be in [0, 2^62]");
  if (a.time_offset && !(std::fabs(*a.time_offset) <= 1e11)) throw dsc::Error("loop: --time-offset must be within +-1e11 s");
  if (a.threads < 1 || a.threads > 1024) throw dsc::Error("loop: --threads must be in 1..1024");
  if (a.verify_threads < 1 || a.verify_threads > 64) throw dsc::Error("loop: --verify-threads must be in 1..64");
  if (a.stride < 1) throw dsc::Error("loop: --stride must be >= 1");
  if (a.verify_candidates < 1) throw dsc::Error("loop: --verify-candidates must be >= 1");
  if (a.track_frames && (*a.track_frames < 0 || *a.track_frames > 1000))
    throw dsc::Error("loop: --track-frames must be in 0..1000");
  if (a.consistency_seconds && !(*a.consistency_seconds >= 0.0 && *a.consistency_seconds <= 1e6))
    throw dsc::Error("loop: --consistency-seconds must be in 0..1e6");
}

int run_loop(const LoopArgs& a) {
  check_loop_args(a);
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
  const std::size_t total = a.max_frames ? std::min(a.max_frames, source.size()) : source.size();
  const std::size_t stride = std::max<std::size_t>(1, a.stride);
  const std::size_t n = (total + stride - 1) / stride;  // frames streamed: 0, stride, 2 stride, ...
  const bool have_times = traj.times.size() >= total;
  const bool have_poses = traj.size() >= total && total > 0;
  if (!have_times) {
    std::fprintf(stderr, "loop: no timestamps: frames are taken 0.1 s apart (10 Hz) for the exclusion window\n");
  }

  const dsc::MethodOptions mo = dsc::cli::method_options(a.network);
  const dsc::MethodPtr method = dsc::make_method(a.method, mo);
  // The threshold: --threshold, else none (with verification: the best --verify-candidates of
  // every frame are verified; without: every frame's best match is reported).
  const bool verify = !a.no_verify;
  const double threshold = a.threshold.value_or(std::numeric_limits<double>::infinity());
  std::string threshold_text = verify ? "none (the best " + std::to_string(a.verify_candidates) + " candidates of every frame are verified)"
                                      : "none (best match of every frame)";
  if (std::isfinite(threshold)) threshold_text = std::to_string(threshold);
  std::fprintf(stderr, "method %s (%s); exclusion %.1f s; threshold %s\n", a.method.c_str(),
               dsc::method_origin(a.method, mo).c_str(), a.exclude_seconds, threshold_text.c_str());

  // The map: loaded (continued) or empty until the first key tells its dimension.
  dsc::LoopClosureConfig lc_config;
  lc_config.exclude_seconds = a.exclude_seconds;
  lc_config.threshold = threshold;
  lc_config.positive_distance_m = a.positive_distance;
  lc_config.lidar_to_pose = traj.Tr;
  std::optional<dsc::Database> map;
  // Which method and model made the map: a loaded map is continued only by them; a saved one records them.
  const dsc::MapOrigin origin{method->name(), dsc::method_made_from(a.method, mo)};
  if (!a.load_db.empty()) map = dsc::cli::load_map(a.load_db, origin);
  if (verify && !dsc::registration_available())
    throw dsc::Error("loop: this dsc was built without Open3D (DSC_WITH_OPEN3D=OFF) and cannot verify loops; pass "
                     "--no-verify for unverified loop closures");
  if (a.optimize && !dsc::pose_graph_optimizer_available())
    throw dsc::Error("loop: --optimize needs Ceres, and this dsc was built without it (DSC_WITH_CERES=OFF)");
  if (!a.plot.empty() && !dsc::eval::plots_available())
    throw dsc::Error("loop: --plot needs cairo, and this dsc was built without it (DSC_BUILD_PLOTS=OFF)");
  lc_config.verify = verify;
  lc_config.verify_candidates = a.verify_candidates;
  lc_config.verify_threads = a.verify_threads;
  if (a.track_frames) lc_config.track_frames = *a.track_frames;
  if (a.consistency_seconds) lc_config.consistency_seconds = *a.consistency_seconds;
  if (a.no_track_prediction) lc_config.track_prediction = false;
  lc_config.registration.algorithm = dsc::cli::registration_algorithm(a.registration, "loop");
  if (a.min_fitness) lc_config.registration.min_fitness = *a.min_fitness;
  if (a.max_rmse) lc_config.registration.max_rmse = *a.max_rmse;
  if (a.min_constraint) lc_config.registration.min_constraint = *a.min_constraint;
  if (a.min_coarse_fitness) lc_config.registration.min_coarse_fitness = *a.min_coarse_fitness;
  if (a.max_offset) lc_config.registration.max_offset = *a.max_offset;
  if (a.min_search_score) lc_config.registration.min_search_score = *a.min_search_score;
  if (a.min_initial_fitness) lc_config.registration.min_initial_fitness = *a.min_initial_fitness;
  if (a.min_check_fitness) lc_config.registration.min_check_fitness = *a.min_check_fitness;
  if (a.coarse_voxel_size) lc_config.registration.coarse_voxel_size = *a.coarse_voxel_size;
  lc_config.registration.global_registration = a.global_registration;
  if (a.plot.size() && !a.optimize) throw dsc::Error("loop: --plot needs --optimize");
  if ((a.optimize || !a.g2o.empty() || !a.out_trajectory.empty()) && !verify)
    throw dsc::Error("loop: --optimize, --g2o and --out-trajectory need verified loops (drop --no-verify)");
  if (!a.out_trajectory.empty() && !a.optimize) throw dsc::Error("loop: --out-trajectory needs --optimize");
  if (!a.out_odometry.empty() && a.odometry.empty() && !a.simulate_drift && !a.optimize && a.g2o.empty())
    throw dsc::Error("loop: --out-odometry writes the pose graph's odometry: give --odometry, --simulate-drift, "
                     "--optimize or --g2o");
  // The initial yaw of a verification: the method's own (Scan Context's column shift, DSC's yaw
  // signature), else a Scan Context of the two scans (M2DP has none).
  const dsc::MethodPtr yaw_method = verify ? dsc::cli::loop_yaw_method(a.method) : nullptr;
  // Errors about the loaded map (its payloads, its key size) name the map file.
  auto about_map = [&](const dsc::Error& e) {
    return a.load_db.empty() ? e : dsc::file_error(a.load_db, e.what());
  };
  std::optional<dsc::LoopPipeline> pipeline_holder;
  try {
    pipeline_holder.emplace(method, dsc::LoopPipelineConfig{lc_config, a.threads}, std::move(map), yaw_method);
  } catch (const dsc::Error& e) {
    throw about_map(e);
  }
  dsc::LoopPipeline& pipeline = *pipeline_holder;
  const dsc::LoopClosure& lc = pipeline.closure();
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

  // Outputs: checked before the work (a path that cannot be written is refused now, not after
  // the run); the CSV is opened now (its temporary is removed on SIGINT / SIGTERM) and
  // committed only after the map was saved, so a failed map leaves the old CSV.
  for (const std::string* path : {&a.save_db, &a.g2o, &a.out_trajectory, &a.out_odometry, &a.plot,
                                  &a.registrations_out, &a.frames_out, &a.relocalised})
    if (!path->empty()) dsc::check_output(*path);
  std::optional<dsc::AtomicFile> csv_file;
  if (!a.out.empty()) csv_file.emplace(a.out);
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

  // The odometry of the pose graph, as LiDAR poses (KITTI camera-0 poses P give Tr^-1 P Tr).
  const bool want_graph = verify && (a.optimize || !a.g2o.empty() || !a.plot.empty() || a.simulate_drift ||
                                     !a.odometry.empty());
  const Eigen::Matrix4d Tr = traj.Tr, Tr_inv = traj.Tr.inverse();
  // Ground truth (camera-0 poses, as poses.txt): the source's poses; for the simulator the poses
  // its scans were rendered at (x, y and yaw of the trajectory, height, pitch and roll of the
  // world's road; the real trajectory's height and tilt, which the scans do not show, would
  // otherwise count as loop and trajectory error).
  std::vector<Eigen::Matrix4d> camera_truth;
  if (have_poses) {
    if (const auto rendered = ds::rendered_lidar_poses(source, total)) {
      for (const auto& L : *rendered) camera_truth.push_back(Tr * L * Tr_inv);
    } else {
      camera_truth.assign(traj.camera_poses.begin(), traj.camera_poses.begin() + std::ptrdiff_t(total));
    }
  }
  const bool tum = a.odometry_format == "tum";
  if (!tum && a.odometry_format != "kitti") throw dsc::Error("loop: --odometry-format is kitti or tum");
  std::vector<Eigen::Matrix4d> odometry, truth;  // LiDAR poses, frames 0..n-1
  std::vector<double> odometry_times;
  if (have_poses)
    for (std::size_t i = 0; i < n; ++i) truth.push_back(Tr_inv * camera_truth[i * stride] * Tr);
  if (!a.odometry.empty() && a.simulate_drift) throw dsc::Error("loop: give --odometry or --simulate-drift, not both");
  if (!a.odometry.empty()) {
    if (tum) {
      auto t = dsc::read_tum(a.odometry);
      odometry = std::move(t.poses);
      odometry_times = std::move(t.times);
    } else {
      for (const auto& P : dsc::io::read_poses(a.odometry)) odometry.push_back(Tr_inv * P * Tr);
    }
    if (odometry.size() < total)
      throw dsc::file_error(a.odometry, std::to_string(odometry.size()) + " poses for " + std::to_string(total) + " frames");
    for (std::size_t i = 0; i < n; ++i) odometry[i] = odometry[i * stride];
    odometry.resize(n);
    if (!odometry_times.empty()) {
      for (std::size_t i = 0; i < n; ++i) odometry_times[i] = odometry_times[i * stride];
      odometry_times.resize(n);
    }
  } else if (a.simulate_drift) {
    if (!have_poses) throw dsc::Error("loop: --simulate-drift needs a source with poses");
    odometry = dsc::simulate_drift(truth, dsc::DriftConfig{}, *a.simulate_drift);
  } else if (have_poses) {
    odometry = truth;  // the recording's poses: the pose graph's odometry and the consistency check's
  } else if (want_graph) {
    throw dsc::Error("loop: the pose graph needs --odometry (the source has no poses)");
  }
  if (odometry_times.empty())
    for (std::size_t i = 0; i < n; ++i)
      odometry_times.push_back(have_times ? traj.times[i * stride] : 0.1 * double(i * stride));
  auto write_trajectory = [&](const std::string& path, const std::vector<Eigen::Matrix4d>& lidar) {
    if (tum) {
      dsc::write_tum(path, {odometry_times, lidar});
    } else {
      std::vector<Eigen::Matrix4d> cam;
      for (const auto& L : lidar) cam.push_back(Tr * L * Tr_inv);
      dsc::io::write_poses(path, cam);
    }
  };

  // Ground truth of the loops (where the source has poses): errors of accepted loops.
  std::vector<double> err_t, err_r;
  std::string registrations_csv = dsc::registrations_csv_header(), frames_csv = dsc::frames_csv_header();
  dsc::TimedPoses relocalised;

  dsc::StreamOptions so;
  so.stride = stride;
  so.max_frames = total;
  so.frame_offset = frame_offset;
  so.time_offset = time_offset;
  so.original_index = &src.original_index;
  if (have_poses) so.truth = &camera_truth;
  std::vector<dsc::StreamedFrame> plan = dsc::stream_plan(source, so);
  if (odometry.size() == plan.size())
    for (std::size_t i = 0; i < plan.size(); ++i) plan[i].odometry = odometry[i];
  dsc::cli::ProgressBar bar("loop " + source.name());
  const auto start = std::chrono::steady_clock::now();
  std::size_t loops = 0;
  auto on_frame = [&](const dsc::LoopFrame& f) {
    if (!header_done) {
      with_yaw = verify || pipeline.method_gives_yaw();
      emit(dsc::loop_csv_header(verify, with_yaw));
      header_done = true;
    }
    if (!a.registrations_out.empty()) registrations_csv += dsc::registrations_csv_lines(f, pipeline);
    if (!a.frames_out.empty()) frames_csv += dsc::frames_csv_line(f);
    if (!f.match || !f.match->reported) return;
    emit(dsc::loop_csv_line(f, verify, with_yaw));
    ++loops;
    if (!verify) return;
    if (f.outcome && std::isfinite(f.outcome->error_m)) {
      err_t.push_back(f.outcome->error_m);
      err_r.push_back(f.outcome->error_deg);
    }
    // The query's LiDAR pose in the frame of the map (of the match's session).
    if (const auto e = lc.database().entry(f.match->match_index); e.pose) {
      relocalised.times.push_back(f.frame.time);
      relocalised.poses.push_back(Tr_inv * *e.pose * Tr * f.match->registration->pose);
    }
  };
  auto progress = [&](std::size_t done, std::size_t count, const std::string&) {
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char status[96];
    std::snprintf(status, sizeof status, "%.1f frames/s, %zu loops", double(done) / std::max(secs, 1e-9), loops);
    bar(done, count, status);
  };
  try {
    pipeline.run(source, plan, on_frame, progress);
  } catch (const dsc::Error& e) {
    if (!a.load_db.empty() && pipeline.frames() == 0) throw about_map(e);  // a map of another method or model
    throw;
  }
  bar.finish();
  const std::vector<dsc::SessionLoop>& session_loops = pipeline.session_loops();

  if (csv_file) {
    csv_file->write(csv.data(), csv.size());
    if (!csv_file->stream().flush()) throw dsc::file_error(a.out, "write failed (disk full?)");
  }
  if (!a.registrations_out.empty()) dsc::write_file_atomic(a.registrations_out, registrations_csv);
  if (!a.frames_out.empty()) dsc::write_file_atomic(a.frames_out, frames_csv);
  if (!a.relocalised.empty()) {
    dsc::write_tum(a.relocalised, relocalised);
    std::fprintf(stderr, "wrote %s: %zu frames placed in the map's frame\n", a.relocalised.c_str(),
                 relocalised.poses.size());
  }
  const bool save_map = !a.save_db.empty() && lc.has_map();
  if (save_map) lc.database().save(a.save_db, origin);
  if (csv_file) csv_file->commit();
  if (save_map) std::fprintf(stderr, "saved %zu entries to %s\n", lc.database().size(), a.save_db.c_str());
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stride > 1) std::fprintf(stderr, "stride %zu: every %zu-th of %zu frames\n", stride, stride, total);
  std::fprintf(stderr, "%zu frames in %.1f s (%.1f frames/s), %zu loop closures reported\n", n, secs,
               double(n) / std::max(secs, 1e-9), loops);
  if (verify)
    std::fprintf(stderr,
                 "verification: %zu frames had candidates verified, %zu candidates%s, %.1f ms each (wall), %.1f ms "
                 "CPU; %.1f ms CPU a frame\n",
                 pipeline.frames_verified(), lc.registrations(),
                 lc.speculative_registrations()
                     ? (" (+" + std::to_string(lc.speculative_registrations()) + " run ahead and not needed)").c_str()
                     : "",
                 1e3 * lc.registration_seconds() / double(std::max<std::size_t>(1, lc.registrations())),
                 1e3 * lc.registration_cpu_seconds() /
                     double(std::max<std::size_t>(1, lc.registrations() + lc.speculative_registrations())),
                 1e3 * lc.registration_cpu_seconds() / double(std::max<std::size_t>(1, n)));
  if (verify && lc.inconsistent_registrations() > 0)
    std::fprintf(stderr, "consistency: %zu accepted registrations disagreed with the recent loops and were dropped\n",
                 lc.inconsistent_registrations());
  if (have_poses && !lc.outcomes().empty()) {
    const dsc::LoopSummary s = lc.summary();
    if (verify) {
      std::fprintf(stderr,
                   "ground truth (a loop is correct when its relative pose is within %.2g m and %.2g deg of the truth, "
                   "in the ground plane; recall is over the %zu frames with a frame < %.1f m away in camera x-z and >= "
                   "%.0f s older in the map):\n"
                   "  verified loops: %zu, %zu correct, %zu wrong; recall %.3f\n"
                   "  relative pose error vs ground truth: median %.3f m %.3f deg, 95th percentile %.3f m %.3f deg\n",
                   lc_config.pose_tolerance_m, lc_config.pose_tolerance_deg, s.revisits, a.positive_distance,
                   a.exclude_seconds, s.reported, s.correct, s.wrong(), s.recall(), percentile(err_t, 0.5),
                   percentile(err_r, 0.5), percentile(err_t, 0.95), percentile(err_r, 0.95));
    } else {
      std::fprintf(stderr,
                   "ground truth (a frame's best match is correct if < %.1f m apart in camera x-z; recall is over the "
                   "%zu frames with such a frame >= %.0f s older in the map):\n"
                   "  at the threshold: %zu reported, precision %.3f, recall %.3f\n"
                   "  best F1 over thresholds: %.3f at distance <= %.6g (precision %.3f, recall %.3f)\n",
                   a.positive_distance, s.revisits, a.exclude_seconds, s.reported, s.precision(), s.recall(),
                   s.best_f1, s.best_threshold, s.best_precision, s.best_recall);
    }
  }

  // The pose graph.
  if (!want_graph) return 0;
  // Odometry edges: the drift model's own information where the drift is simulated (and no sigma
  // given), else the given or default sigmas per step.
  const bool drift_model = a.simulate_drift && !a.odometry_sigma_t && !a.odometry_sigma_r;
  const auto odometry_graph = [&] {
    return drift_model ? dsc::odometry_graph(odometry, dsc::DriftConfig{})
                       : dsc::odometry_graph(odometry, dsc::odometry_information(a.odometry_sigma_t.value_or(0.02),
                                                                                 a.odometry_sigma_r.value_or(0.001)));
  };
  dsc::PoseGraph g = pipeline.with_session_loops(odometry_graph());
  if (!a.out_odometry.empty()) write_trajectory(a.out_odometry, odometry);
  if (!a.g2o.empty()) {
    dsc::write_g2o(a.g2o, g);
    std::fprintf(stderr, "wrote %s: %zu vertices, %zu edges (%zu loops)\n", a.g2o.c_str(), g.poses.size(),
                 g.edges.size(), session_loops.size());
  }
  if (!a.optimize) return 0;
  const auto t0 = std::chrono::steady_clock::now();
  const dsc::PoseGraphSummary ps = dsc::optimize_pose_graph(g, {});
  std::fprintf(stderr, "pose graph: %zu loops, cost %.4g -> %.4g in %d iterations (%.2f s)%s\n", session_loops.size(),
               ps.initial_cost, ps.final_cost, ps.iterations,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
               ps.converged ? "" : ", not converged");
  if (!a.out_trajectory.empty()) write_trajectory(a.out_trajectory, g.poses);
  if (!truth.empty()) {
    const dsc::AteParts before = dsc::ate_parts(odometry, truth), after = dsc::ate_parts(g.poses, truth);
    std::fprintf(stderr,
                 "absolute trajectory error (RMSE after SE(3) alignment): %.3f m before, %.3f m after (%.1fx); "
                 "horizontal %.3f -> %.3f m, vertical %.3f -> %.3f m\n",
                 before.rmse, after.rmse, before.rmse / std::max(after.rmse, 1e-12), before.horizontal,
                 after.horizontal, before.vertical, after.vertical);
    // The same graph with each loop's measured pose replaced by its true one: what loops at
    // these frames can give at best (the rest is drift between and beyond them).
    dsc::PoseGraph exact = odometry_graph();
    for (const auto& l : session_loops)
      exact.edges.push_back({l.match, l.query, truth[l.match].inverse() * truth[l.query], l.information, true});
    dsc::optimize_pose_graph(exact, {});
    const dsc::AteParts bound = dsc::ate_parts(exact.poses, truth);
    std::fprintf(stderr, "  the same loops at their true relative poses: %.3f m after (horizontal %.3f, vertical %.3f)\n",
                 bound.rmse, bound.horizontal, bound.vertical);
  }
  if (!a.plot.empty()) {
    auto xy = [](const std::vector<Eigen::Matrix4d>& P, const std::vector<Eigen::Matrix4d>* align_to) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      if (align_to) {
        Eigen::Matrix3Xd A(3, Eigen::Index(P.size())), B(3, Eigen::Index(P.size()));
        for (std::size_t i = 0; i < P.size(); ++i) {
          A.col(Eigen::Index(i)) = P[i].topRightCorner<3, 1>();
          B.col(Eigen::Index(i)) = (*align_to)[i].topRightCorner<3, 1>();
        }
        T = Eigen::umeyama(A, B, false);
      }
      std::vector<Eigen::Vector2d> out;
      for (const auto& p : P) out.push_back((T * p).topRightCorner<2, 1>());
      return out;
    };
    const std::vector<Eigen::Matrix4d>* ref = truth.empty() ? nullptr : &truth;
    std::vector<dsc::eval::TrajectoryLine> lines;
    if (ref) lines.push_back({"ground truth", xy(truth, nullptr)});
    lines.push_back({"odometry", xy(odometry, ref)});
    lines.push_back({"optimised", xy(g.poses, ref)});
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    for (const auto& l : session_loops) pairs.emplace_back(l.match, l.query);
    dsc::eval::plot_trajectories(a.plot, "dsc loop " + source.name() + ": trajectory before / after the pose graph",
                                 lines, pairs, lines.size() - 1);
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
  return 0;
}

}  // namespace

DSC_COMMAND("loop", "Online loop closure over a sequence: verified loops with relative poses (CSV, g2o), pose graph",
            [](CLI::App& sub) {
              auto a = std::make_shared<LoopArgs>();
              dsc::cli::add_input_options(sub, a->input);
              sub.add_option("--sim", a->sim, "stream the simulator along this real KITTI trajectory, e.g. 00");
              dsc::cli::add_sim_options(sub, a->simulator);
              std::string methods;
              for (const auto& m : dsc::available_methods()) methods += (methods.empty() ? "" : ", ") + m;
              sub.add_option("--method", a->method,
                             "the place-recognition method: " + methods + ", or dsc-yawN (N yaw hypotheses)")
                  ->capture_default_str();
              dsc::cli::add_model_options(sub, a->network);
              sub.add_option("--threshold", a->threshold,
                             "verify / report only candidates whose distance (L2 of keys; -similarity for re-ranking "
                             "methods and the shipped dsc model) is <= this. Default: none (with verification the "
                             "best --verify-candidates of every frame are verified; with --no-verify every frame's "
                             "best match is reported)");
              sub.add_option("--exclude-seconds", a->exclude_seconds,
                             "only frames at least this much older than the query are candidates")
                  ->capture_default_str();
              sub.add_option("--positive-distance", a->positive_distance,
                             "metres (camera x-z): with --no-verify a match this close counts as correct in the summary; "
                             "frames with an older frame this close are the revisits recall is counted over")
                  ->capture_default_str();
              sub.add_option("--out", a->out, "write the CSV here (atomically) instead of stdout");
              sub.add_option("--save-db", a->save_db, "save the map (database file) at the end");
              sub.add_option("--load-db", a->load_db, "continue the map of this database file");
              sub.add_option("--frame-offset", a->frame_offset, "id of the first new frame (default 0, or after --load-db's last)");
              sub.add_option("--time-offset", a->time_offset,
                             "seconds added to the new frames' times (default 0, or after --load-db's last + exclusion)");
              sub.add_option("--max-frames", a->max_frames, "stream only the first N frames");
              sub.add_option("--stride", a->stride,
                             "stream every N-th frame only (quick runs; ids stay the source's frame numbers; the "
                             "odometry and trajectories hold the streamed frames)")
                  ->capture_default_str();
              sub.add_option("--threads", a->threads, "describe() worker threads")->capture_default_str();
              sub.add_option("--verify-threads", a->verify_threads,
                             "candidates of a frame verified at once (the same loops; 1: one after another)")
                  ->capture_default_str();
              sub.add_flag("--no-verify", a->no_verify,
                           "report the best match by descriptor distance alone (no registration, old CSV)");
              sub.add_option("--verify-candidates", a->verify_candidates,
                             "register up to this many best candidates a frame; the first accepted is the loop")
                  ->capture_default_str();
              sub.add_option("--registration", a->registration, "point-to-plane or gicp (Open3D's generalized ICP)")->capture_default_str();
              sub.add_option("--odometry", a->odometry,
                             "odometry poses, one per frame: KITTI camera-0 poses (as poses.txt) or TUM (--odometry-format)");
              sub.add_option("--odometry-format", a->odometry_format, "kitti or tum (TUM: LiDAR poses)")->capture_default_str();
              sub.add_option("--simulate-drift", a->simulate_drift,
                             "odometry = the source's poses (the simulator's: those it rendered at) with drift from this "
                             "seed (docs/loop_closure.md)");
              sub.add_option("--odometry-sigma", a->odometry_sigma_t,
                             "metres, sigma of an odometry step (default 0.02; with --simulate-drift and neither sigma "
                             "given, each step is weighed by the drift model's own sigmas)");
              sub.add_option("--odometry-sigma-rotation", a->odometry_sigma_r,
                             "radians, sigma of an odometry step (default 0.001)");
              sub.add_option("--g2o", a->g2o, "write the pose graph (odometry + loop edges) as g2o");
              sub.add_flag("--optimize", a->optimize, "optimise the pose graph (Ceres, Huber loss on loops)");
              sub.add_option("--out-trajectory", a->out_trajectory, "the optimised trajectory, in the odometry's convention");
              sub.add_option("--out-odometry", a->out_odometry, "the odometry used (e.g. the drifted one), same convention");
              sub.add_option("--plot", a->plot, "PNG: trajectory before and after the optimisation with the loops");
              sub.add_option("--min-fitness", a->min_fitness, "accept a registration from this fitness (default 0.85)");
              sub.add_option("--max-rmse", a->max_rmse, "accept a registration up to this inlier RMSE, metres (0.55)");
              sub.add_option("--min-constraint", a->min_constraint,
                             "accept a registration from this weakest-direction constraint (0.02)");
              sub.add_option("--min-coarse-fitness", a->min_coarse_fitness,
                             "reject a registration whose fitness at the coarse stage's pose is below this without "
                             "running the fine stage (default 0.75; 0 runs every fine stage)");
              sub.add_option("--track-frames", a->track_frames,
                             "after a verified loop to map frame j, the next N frames verify j's neighbours in the map "
                             "first (a revisit continues; 0: off)");
              sub.add_flag("--no-track-prediction", a->no_track_prediction,
                           "register a tracked candidate from the pose search only, not first from the pose the last "
                           "loop predicts through the odometry");
              sub.add_option("--consistency-seconds", a->consistency_seconds,
                             "compare each accepted registration with the loops of the last S seconds through the "
                             "odometry (--odometry, --simulate-drift, else the recording's poses) and drop it where it "
                             "disagrees with at least 2 more of them than it agrees with (default 10; 0: off)");
              sub.add_flag("--global-registration", a->global_registration,
                           "where ICP from the pose search fails, try once more from Open3D's FPFH + RANSAC global "
                           "registration (~50x the search's cost; docs/loop_closure.md)");
              sub.add_option("--max-offset", a->max_offset,
                             "accept a registration up to this estimated sensor offset, metres (default 15)");
              sub.add_option("--min-search-score", a->min_search_score,
                             "reject a candidate whose initial pose search scores below this without ICP");
              sub.add_option("--min-initial-fitness", a->min_initial_fitness,
                             "reject a registration whose fitness at its initial pose is below this before any ICP "
                             "iteration (0: off)");
              sub.add_option("--min-check-fitness", a->min_check_fitness,
                             "reject a registration whose fitness after the first 5 coarse ICP iterations is below this "
                             "(0: off)");
              sub.add_option("--coarse-voxel-size", a->coarse_voxel_size,
                             "the coarse ICP stage registers the query's points averaged per cube of this size, metres "
                             "(a multi-scale ICP; default 2; 0: the scan's own 1 m voxels)");
              sub.add_option("--frames-out", a->frames_out,
                             "CSV of every frame with ground truth: distance to the nearest older frame, the loop, "
                             "its pose error and whether it is correct (for benchmarks)");
              sub.add_option("--registrations-out", a->registrations_out,
                             "CSV of every candidate registered (fitness, rmse, constraint, accepted, ground truth; of the accepted yaw "
                             "hypothesis, else the descriptor's)");
              sub.add_option("--relocalised", a->relocalised,
                             "TUM file: each verified frame's LiDAR pose in the frame of its match's map entry "
                             "(multi-session: the loaded map's frame)");
              return [a] { return run_loop(*a); };
            });
