// `dsc ros2`: the loop pipeline as a live ROS 2 node over DDS (Cyclone DDS, no ROS 2 needed).
// Subscribes to a sensor_msgs/msg/PointCloud2 topic (DDS rt/<topic>; best effort keep last 5 as
// rclcpp's SensorDataQoS, or --reliable), runs every cloud through dsc::LoopPipeline in arrival
// order (frame ids 0, 1, ... in that order; times the clouds' header stamps), and publishes each
// verified loop on <prefix>/loop_pose (geometry_msgs/msg/PoseWithCovarianceStamped) and
// <prefix>/loop_closure (dsc_msgs/msg/LoopClosure). The loops also go out as `dsc loop`'s CSV
// (stdout or --out). With --odometry-topic (nav_msgs/msg/Odometry) the pose graph of odometry and
// loops is optimised after every loop and at the end and published on <prefix>/path
// (nav_msgs/msg/Path). SIGINT / SIGTERM stop it after the frame in hand: the map is saved
// (--save-db), the CSV written, exit 0. docs/ros2.md.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "cli.hpp"
#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/loop_pipeline.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/pose_graph.hpp"
#include "dsc/registration.hpp"
#include "dsc/ros2.hpp"

namespace {

namespace r2 = dsc::ros2;
using Clock = std::chrono::steady_clock;

struct Ros2Args {
  std::string topic = "/points";
  bool reliable = false;
  std::uint32_t depth = 0;  // 0: the profile's (5 best effort, 10 reliable)
  std::string prefix = "/dsc";
  std::string method = "dsc";
  dsc::cli::ModelArgs network;
  std::optional<double> threshold;
  double exclude_seconds = 30.0;
  int verify_candidates = 3;
  std::optional<int> track_frames;
  std::string registration = "point-to-plane";
  std::string out, save_db, load_db, latency_out;
  std::size_t max_frames = 0;
  double wait_publisher = 0.0;
  bool until_publisher_leaves = false;
  std::size_t wait_subscribers = 0;
  // The pose graph: odometry in, optimised path out.
  std::string odometry_topic, out_trajectory;
  double odometry_sigma_t = 0.02, odometry_sigma_r = 0.001, odometry_tolerance = 0.01;
};

// SIGINT / SIGTERM while clouds are processed: stop after the frame in hand. A second signal (and
// any after the loop) goes to the handlers main() installed (unfinished outputs removed, 130 / 143).
volatile std::sig_atomic_t g_stop = 0;
void (*g_previous_int)(int) = SIG_DFL;
void (*g_previous_term)(int) = SIG_DFL;
extern "C" void on_stop(int sig) {
  g_stop = sig;
  std::signal(sig, sig == SIGINT ? g_previous_int : g_previous_term);
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

// The nearest-rank q-quantile (NaN of none).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  const auto k = static_cast<std::ptrdiff_t>(std::lround(q * double(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

int run_ros2(const Ros2Args& a) {
  if (!(a.exclude_seconds >= 0.0) || !std::isfinite(a.exclude_seconds))
    throw dsc::Error("ros2: --exclude-seconds must be a finite number >= 0");
  if (a.verify_candidates < 1) throw dsc::Error("ros2: --verify-candidates must be >= 1");
  if (a.depth > 100000) throw dsc::Error("ros2: --depth must be at most 100000 (0: the profile's)");
  if (!(a.wait_publisher >= 0.0)) throw dsc::Error("ros2: --wait-publisher must be >= 0");
  const auto algorithm = dsc::cli::registration_algorithm(a.registration, "ros2");
  if (!dsc::registration_available())
    throw dsc::Error("ros2: this dsc was built without Open3D (DSC_WITH_OPEN3D=OFF): loops cannot be verified, "
                     "and only verified loops (with a relative pose) are published");
  if (!a.odometry_topic.empty() && !dsc::pose_graph_optimizer_available())
    throw dsc::Error("ros2: --odometry-topic optimises the pose graph, and this dsc was built without Ceres "
                     "(DSC_WITH_CERES=OFF)");
  if (!a.out_trajectory.empty() && a.odometry_topic.empty())
    throw dsc::Error("ros2: --out-trajectory writes the optimised path: give --odometry-topic");
  if (!(a.odometry_sigma_t > 0) || !(a.odometry_sigma_r > 0) || !(a.odometry_tolerance >= 0))
    throw dsc::Error("ros2: --odometry-sigma and --odometry-sigma-rotation must be > 0, --odometry-tolerance >= 0");
  const std::uint32_t domain = r2::domain_id(std::getenv("ROS_DOMAIN_ID"));
  r2::Qos qos = a.reliable ? r2::reliable_qos() : r2::sensor_data_qos();
  if (a.depth) qos.depth = a.depth;
  r2::dds_topic(a.topic);  // names checked before anything joins the network
  r2::dds_topic(a.prefix + "/loop_pose");
  if (!a.odometry_topic.empty()) r2::dds_topic(a.odometry_topic);

  // The pipeline, as `dsc loop` configures it.
  const dsc::MethodOptions mo = dsc::cli::method_options(a.network);
  const dsc::MethodPtr method = dsc::make_method(a.method, mo);
  dsc::LoopClosureConfig lc;
  lc.exclude_seconds = a.exclude_seconds;
  lc.threshold = a.threshold.value_or(std::numeric_limits<double>::infinity());
  lc.verify = true;
  lc.verify_candidates = a.verify_candidates;
  if (a.track_frames) lc.track_frames = *a.track_frames;
  lc.registration.algorithm = algorithm;
  std::optional<dsc::Database> map;
  // A loaded map is continued only by the method and model that made it; a saved one records them.
  const dsc::MapOrigin origin{method->name(), dsc::method_made_from(a.method, mo)};
  if (!a.load_db.empty()) map = dsc::cli::load_map(a.load_db, origin);
  std::optional<dsc::LoopPipeline> holder;
  try {
    holder.emplace(method, dsc::LoopPipelineConfig{lc, 1}, std::move(map), dsc::cli::loop_yaw_method(a.method));
  } catch (const dsc::Error& e) {
    if (a.load_db.empty()) throw;
    throw dsc::file_error(a.load_db, e.what());
  }
  dsc::LoopPipeline& pipeline = *holder;
  // Frames continue a loaded map: ids after its last, times from --exclude-seconds after its last.
  const std::int64_t frame_offset = a.load_db.empty() ? 0 : pipeline.closure().last_frame().value_or(-1) + 1;
  std::optional<double> time_offset;
  if (a.load_db.empty() || !pipeline.closure().last_time()) time_offset = 0.0;

  std::optional<dsc::AtomicFile> csv_file;
  if (!a.out.empty()) csv_file.emplace(a.out);
  std::string csv = dsc::loop_csv_header(true, true);
  auto emit = [&](const std::string& s) {
    if (csv_file) {
      csv_file->write(s.data(), s.size());
    } else {
      std::fputs(s.c_str(), stdout);
      std::fflush(stdout);
    }
  };
  emit(csv);

  r2::Participant dds(domain);
  r2::LoopPublisher loops(dds, a.prefix);
  g_previous_int = std::signal(SIGINT, on_stop);
  g_previous_term = std::signal(SIGTERM, on_stop);
  if (a.wait_subscribers) {
    std::fprintf(stderr, "dsc ros2: waiting for %zu subscriber(s) of %s\n", a.wait_subscribers, loops.closure_topic().c_str());
    while (!g_stop && loops.subscribers() < a.wait_subscribers) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // The pose graph: every frame's odometry pose (the sample nearest its stamp), the session's
  // loops; optimised after every loop and at the end, published as nav_msgs/msg/Path. Odometry
  // is subscribed to before the clouds (its samples must not come before its subscription).
  std::optional<r2::OdometrySubscriber> odometry_in;
  std::optional<r2::PathPublisher> path_out;
  if (!a.odometry_topic.empty()) {
    odometry_in.emplace(dds, a.odometry_topic, r2::Qos{qos.reliable, 1000});
    path_out.emplace(dds, a.prefix + "/path");
  }
  r2::CloudSubscriber points(dds, a.topic, qos);
  std::vector<r2::TimedPose> odometry;  // the samples a frame may still need, by stamp
  std::vector<r2::Stamp> frame_stamps;  // this stream's frames
  // Each frame's odometry pose, once final (nullopt: no sample within the tolerance); frames from
  // `settled` on wait for a sample at or after their stamp (a nearer one may still come).
  std::vector<std::optional<Eigen::Matrix4d>> frame_odometry;
  std::size_t settled = 0;
  std::vector<r2::TimedPose> path;
  const auto stamp_ns = [](r2::Stamp s) { return std::int64_t{s.sec} * 1000000000 + s.nanosec; };
  const auto earlier = [&](const r2::TimedPose& x, const r2::TimedPose& y) { return stamp_ns(x.stamp) < stamp_ns(y.stamp); };
  const auto tolerance = static_cast<std::int64_t>(a.odometry_tolerance * 1e9);
  // The sample nearest frame i, within the tolerance.
  auto nearest = [&](std::size_t i) -> std::optional<Eigen::Matrix4d> {
    const auto t = stamp_ns(frame_stamps[i]);
    const auto it = std::lower_bound(odometry.begin(), odometry.end(), r2::TimedPose{frame_stamps[i], {}}, earlier);
    const r2::TimedPose* best = it != odometry.end() ? &*it : nullptr;
    if (it != odometry.begin() && (!best || t - stamp_ns(std::prev(it)->stamp) <= stamp_ns(it->stamp) - t))
      best = &*std::prev(it);
    if (!best || std::llabs(stamp_ns(best->stamp) - t) > tolerance) return std::nullopt;
    return best->pose;
  };
  // Every turn of the loop below (the reader keeps the last 1000 samples only): new samples in,
  // frames settled, samples no frame can need any more dropped.
  auto take_odometry = [&] {
    if (!odometry_in) return;
    for (const auto& o : odometry_in->take()) odometry.push_back(o);
    if (!std::is_sorted(odometry.begin(), odometry.end(), earlier)) std::stable_sort(odometry.begin(), odometry.end(), earlier);
    frame_odometry.resize(frame_stamps.size());
    for (; settled < frame_stamps.size(); ++settled) {
      if (odometry.empty() || stamp_ns(odometry.back().stamp) < stamp_ns(frame_stamps[settled])) break;
      frame_odometry[settled] = nearest(settled);
    }
    if (frame_stamps.empty()) return;
    const r2::Stamp keep_from = frame_stamps[std::min(settled, frame_stamps.size() - 1)];
    auto it = std::lower_bound(odometry.begin(), odometry.end(), r2::TimedPose{keep_from, {}}, earlier);
    if (it != odometry.begin()) odometry.erase(odometry.begin(), std::prev(it));
  };
  // Optimises the graph of every frame's odometry and the session's loops and publishes it; false
  // (and the first frame without odometry in `missing`) where a frame has none. `final`: frames
  // still waiting take the nearest sample there is.
  auto optimise = [&](bool final, std::string* missing) {
    take_odometry();
    std::vector<Eigen::Matrix4d> poses;
    for (std::size_t i = 0; i < frame_stamps.size(); ++i) {
      const std::optional<Eigen::Matrix4d> p = i < settled ? frame_odometry[i] : final ? nearest(i) : std::nullopt;
      if (!p) {
        if (missing) *missing = "the frame stamped " + r2::loop_pose_frame("", frame_stamps[i]).substr(1);
        return false;
      }
      poses.push_back(*p);
    }
    if (poses.empty()) return false;
    dsc::PoseGraph g = pipeline.with_session_loops(
        dsc::odometry_graph(poses, dsc::odometry_information(a.odometry_sigma_t, a.odometry_sigma_r)));
    dsc::optimize_pose_graph(g, {});
    path.clear();
    for (std::size_t i = 0; i < g.poses.size(); ++i) path.push_back({frame_stamps[i], g.poses[i]});
    path_out->publish(frame_stamps.back(), odometry_in->frame_id(), path);
    return true;
  };
  std::fprintf(stderr,
               "dsc ros2: domain %u; subscribed to %s (%s, sensor_msgs/msg/PointCloud2, %s, keep last %u); loops on "
               "%s and %s; method %s (%s), exclusion %.1f s\n",
               domain, a.topic.c_str(), r2::dds_topic(a.topic).c_str(), qos.reliable ? "reliable" : "best effort",
               qos.depth, loops.pose_topic().c_str(), loops.closure_topic().c_str(), a.method.c_str(),
               dsc::method_origin(a.method, mo).c_str(), a.exclude_seconds);

  const auto start = Clock::now();
  std::unordered_map<dsc::FrameId, r2::Stamp> stamps;
  std::vector<double> latency_ms, process_ms_all, noverify_ms;
  std::string latency_csv = "frame,stamp,points,queue_ms,process_ms,verify_cpu_ms,latency_ms,loop\n";
  std::size_t frames = 0, n_loops = 0;
  bool waiting_said = false, left_said = false, mismatch_said = false;
  std::string stop_reason;
  while (!g_stop) {
    if (a.max_frames && frames >= a.max_frames) {
      stop_reason = "--max-frames reached";
      break;
    }
    std::optional<r2::ReceivedCloud> c = points.next(0.1);
    take_odometry();
    const r2::CloudSubscriber::Status st = points.status();
    if (!st.mismatches.empty() && !mismatch_said) {
      if (st.publishers == 0 && frames == 0) throw dsc::Error("ros2: " + st.mismatches.front().message);
      std::fprintf(stderr, "dsc ros2: warning: %s\n", st.mismatches.front().message.c_str());
      mismatch_said = true;
    }
    if (!c) {
      if (!st.had_publisher && a.wait_publisher > 0 && seconds_since(start) > a.wait_publisher)
        throw dsc::Error("ros2: no publisher of " + a.topic + " (" + r2::dds_topic(a.topic) + ", " +
                         r2::kPointCloud2Type + ") in DDS domain " + std::to_string(domain) + " within " +
                         seconds_text(a.wait_publisher) + " s (--wait-publisher)");
      if (!st.had_publisher && !waiting_said) {
        std::fprintf(stderr, "dsc ros2: waiting for a publisher of %s\n", a.topic.c_str());
        waiting_said = true;
      }
      if (st.had_publisher && st.publishers == 0 && st.queued == 0) {
        if (a.until_publisher_leaves) {
          stop_reason = "the publisher of " + a.topic + " left";
          break;
        }
        if (!left_said) std::fprintf(stderr, "dsc ros2: the publisher of %s left; waiting for one\n", a.topic.c_str());
        left_said = true;
      } else if (st.publishers > 0) {
        left_said = false;
      }
      continue;
    }
    const dsc::FrameId id = frame_offset + static_cast<dsc::FrameId>(frames);
    const double stamp = c->stamp.seconds();
    if (!time_offset) time_offset = *pipeline.closure().last_time() + a.exclude_seconds + 1e-3 - stamp;
    stamps[id] = c->stamp;
    frame_stamps.push_back(c->stamp);
    const auto t0 = Clock::now();
    const dsc::LoopFrame f = pipeline.process(c->cloud, id, stamp + *time_offset);
    ++frames;
    bool loop = false;
    double verify_s = 0.0;
    if (f.match) verify_s = f.match->verify_cpu_seconds;
    if (f.match && f.match->reported && f.match->registration) {
      const dsc::LoopMatch& m = *f.match;
      r2::LoopMessage msg;
      msg.query_frame = m.query;
      msg.match_frame = m.match;
      msg.query_stamp = c->stamp;
      const auto it = stamps.find(m.match);
      msg.match_stamp = it != stamps.end() ? it->second : r2::to_stamp(m.match_time);
      msg.frame_id = c->frame_id;
      msg.pose = m.registration->pose;
      msg.information = m.registration->information;
      msg.distance = m.distance;
      msg.yaw = m.yaw ? *m.yaw : std::nan("");
      msg.fitness = m.registration->fitness;
      msg.rmse = m.registration->rmse;
      loops.publish(msg);
      emit(dsc::loop_csv_line(f, true, true));
      ++n_loops;
      loop = true;
      if (odometry_in) optimise(false, nullptr);
    }
    const auto t1 = Clock::now();
    const double queue_ms = 1e3 * std::chrono::duration<double>(t0 - c->received).count();
    const double process_ms = 1e3 * std::chrono::duration<double>(t1 - t0).count();
    const double total_ms = queue_ms + process_ms;
    latency_ms.push_back(total_ms);
    process_ms_all.push_back(process_ms);
    noverify_ms.push_back(process_ms - 1e3 * verify_s);
    char line[256];
    std::snprintf(line, sizeof line, "%lld,%.9f,%zu,%.3f,%.3f,%.3f,%.3f,%d\n", static_cast<long long>(id), stamp,
                  c->cloud.points.size(), queue_ms, process_ms, 1e3 * verify_s, total_ms, int(loop));
    latency_csv += line;
    if (frames == 1)
      std::fprintf(stderr, "dsc ros2: first cloud: %zu points (%zu x %zu), frame '%s', %zu bytes\n",
                   c->cloud.points.size(), c->height, c->width, c->frame_id.c_str(), c->bytes);
  }
  if (g_stop) stop_reason = g_stop == SIGINT ? "interrupted (SIGINT)" : "terminated (SIGTERM)";
  std::signal(SIGINT, g_previous_int);
  std::signal(SIGTERM, g_previous_term);

  if (odometry_in && !frame_stamps.empty()) {
    std::string missing;
    if (optimise(true, &missing)) {
      std::fprintf(stderr, "dsc ros2: published the optimised path of %zu frames (%zu loops) on %s/path\n", path.size(),
                   pipeline.session_loops().size(), a.prefix.c_str());
      if (!a.out_trajectory.empty()) {
        dsc::TimedPoses t;
        for (const auto& p : path) {
          t.times.push_back(p.stamp.seconds());
          t.poses.push_back(p.pose);
        }
        dsc::write_tum(a.out_trajectory, t);
      }
    } else {
      std::fprintf(stderr, "dsc ros2: warning: no path: %s has no odometry on %s within %.3f s\n", missing.c_str(),
                   a.odometry_topic.c_str(), a.odometry_tolerance);
    }
    path_out->wait_for_acks(2.0);
  }
  // Late readers of the loops get what was published before we leave.
  loops.wait_for_acks(2.0);
  const r2::CloudSubscriber::Status st = points.status();
  if (csv_file) csv_file->commit();
  if (!a.latency_out.empty()) dsc::write_file_atomic(a.latency_out, latency_csv);
  const dsc::LoopClosure& closure = pipeline.closure();
  if (!a.save_db.empty() && closure.has_map()) {
    closure.database().save(a.save_db, origin);
    std::fprintf(stderr, "dsc ros2: saved %zu entries to %s\n", closure.database().size(), a.save_db.c_str());
  }
  const double secs = seconds_since(start);
  std::fprintf(stderr,
               "dsc ros2: stopped: %s. %zu clouds received, %zu processed, %zu left unprocessed, %zu lost by DDS; "
               "at most %zu queued; %zu loops published in %.1f s\n",
               stop_reason.c_str(), st.received, frames, st.queued, st.lost, st.max_queued, n_loops, secs);
  if (!latency_ms.empty())
    std::fprintf(stderr,
                 "dsc ros2: latency from receipt to loop message: median %.1f ms, 95th percentile %.1f ms (with the "
                 "wait in the queue); processing a cloud: median %.1f ms, 95th percentile %.1f ms; without "
                 "verification: median %.1f ms, 95th percentile %.1f ms\n",
                 quantile(latency_ms, 0.5), quantile(latency_ms, 0.95), quantile(process_ms_all, 0.5),
                 quantile(process_ms_all, 0.95), quantile(noverify_ms, 0.5), quantile(noverify_ms, 0.95));
  return 0;
}

}  // namespace

DSC_COMMAND("ros2", "Live ROS 2 loop closure over DDS: PointCloud2 in, verified loops out (no ROS 2 needed)",
            [](CLI::App& sub) {
              auto a = std::make_shared<Ros2Args>();
              sub.footer(
                  "Joins the DDS domain of ROS_DOMAIN_ID (default 0) with Cyclone DDS; CYCLONEDDS_URI configures it "
                  "(network interfaces, peers). Loops go out on <prefix>/loop_pose "
                  "(geometry_msgs/msg/PoseWithCovarianceStamped: the query scan's pose in the match scan's frame, "
                  "header.stamp the query's stamp, header.frame_id '<frame>@<match sec>.<nanosec>') and "
                  "<prefix>/loop_closure (dsc_msgs/msg/LoopClosure, every field), reliable; with --odometry-topic the "
                  "optimised path on <prefix>/path (nav_msgs/msg/Path). docs/ros2.md.");
              sub.add_option("--topic", a->topic, "sensor_msgs/msg/PointCloud2 topic to subscribe to")->capture_default_str();
              sub.add_flag("--reliable", a->reliable,
                           "subscribe reliable (keep last 10, rclcpp's default profile) instead of best effort (keep "
                           "last 5, SensorDataQoS); a best-effort publisher does not match it");
              sub.add_option("--depth", a->depth, "history depth of the subscription (default: the profile's)");
              sub.add_option("--prefix", a->prefix, "namespace of the loop topics")->capture_default_str();
              sub.add_option("--method", a->method, "dsc, dsc-yawN, sc, isc, m2dp, iris")->capture_default_str();
              dsc::cli::add_model_options(sub, a->network);
              sub.add_option("--threshold", a->threshold,
                             "verify only candidates whose descriptor distance is <= this (default: none, the best "
                             "--verify-candidates of every frame are verified)");
              sub.add_option("--exclude-seconds", a->exclude_seconds,
                             "only frames at least this much older (by header stamp) are candidates")
                  ->capture_default_str();
              sub.add_option("--verify-candidates", a->verify_candidates, "register up to this many candidates a frame")
                  ->capture_default_str();
              sub.add_option("--track-frames", a->track_frames, "as dsc loop --track-frames");
              sub.add_option("--registration", a->registration, "point-to-plane or gicp")->capture_default_str();
              sub.add_option("--out", a->out, "write the loops CSV (dsc loop's columns) here instead of stdout");
              sub.add_option("--save-db", a->save_db, "save the map when stopped (SIGINT, SIGTERM, end of stream)");
              sub.add_option("--load-db", a->load_db, "continue the map of this database file");
              sub.add_option("--latency-out", a->latency_out,
                             "CSV of every frame: queue wait, processing, verification and total milliseconds");
              sub.add_option("--max-frames", a->max_frames, "stop after this many clouds");
              sub.add_option("--wait-publisher", a->wait_publisher,
                             "seconds: exit with an error when no publisher of --topic appeared by then (default: "
                             "wait for ever)");
              sub.add_flag("--until-publisher-leaves", a->until_publisher_leaves,
                           "stop when the last publisher of --topic left and its clouds are processed (replays)");
              sub.add_option("--wait-subscribers", a->wait_subscribers,
                             "subscribe to the clouds only once this many readers of the loop topics matched (so "
                             "that a back end started with a replay gets every loop)");
              sub.add_option("--odometry-topic", a->odometry_topic,
                             "nav_msgs/msg/Odometry of the LiDAR (pose.pose: the LiDAR frame's pose): every frame "
                             "takes the sample nearest its stamp; the pose graph of odometry and loops is optimised "
                             "after every loop and at the end and published on <prefix>/path (nav_msgs/msg/Path)");
              sub.add_option("--odometry-tolerance", a->odometry_tolerance,
                             "seconds: the largest stamp difference of a frame and its odometry sample")
                  ->capture_default_str();
              sub.add_option("--odometry-sigma", a->odometry_sigma_t, "metres, sigma of an odometry step")->capture_default_str();
              sub.add_option("--odometry-sigma-rotation", a->odometry_sigma_r, "radians, sigma of an odometry step")
                  ->capture_default_str();
              sub.add_option("--out-trajectory", a->out_trajectory, "the optimised path at the end, TUM (LiDAR poses)");
              return [a] { return run_ros2(*a); };
            });
