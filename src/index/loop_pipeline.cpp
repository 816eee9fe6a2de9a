#include "dsc/loop_pipeline.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "dsc/error.hpp"

namespace dsc {

namespace {
constexpr double kDegPerRad = 57.29577951308232;
}  // namespace

std::vector<StreamedFrame> stream_plan(const FrameSource& source, const StreamOptions& o) {
  if (o.stride < 1) throw Error("loop pipeline: the stride must be >= 1");
  const Trajectory& traj = source.trajectory();
  const std::size_t total = o.max_frames ? std::min(o.max_frames, source.size()) : source.size();
  const bool have_times = traj.times.size() >= total;
  std::vector<StreamedFrame> out;
  for (std::size_t i = 0; i < total; i += o.stride) {
    StreamedFrame f;
    f.source_index = i;
    const std::size_t number = o.original_index && o.original_index->size() > i ? (*o.original_index)[i] : i;
    f.id = o.frame_offset + std::int64_t(number);
    f.time = (have_times ? traj.times[i] : 0.1 * double(i)) + o.time_offset;
    if (o.truth && o.truth->size() > i) f.camera_pose = (*o.truth)[i];
    out.push_back(f);
  }
  return out;
}

LoopPipeline::LoopPipeline(MethodPtr method, LoopPipelineConfig config, std::optional<Database> map,
                           MethodPtr yaw_method)
    : method_(method), config_(config), closure_(std::move(method), config.closure, std::move(map), std::move(yaw_method)) {}

LoopFrame LoopPipeline::finish(std::size_t index, const StreamedFrame& frame, Descriptor d,
                               std::optional<FrameGeometry> g) {
  LoopFrame f;
  f.index = index;
  f.frame = frame;
  if (streamed_ == 0) method_yaw_ = method_->relative_yaw(d, d).has_value();
  f.match = closure_.process(std::move(d), frame.id, frame.time, frame.camera_pose, std::move(g), frame.odometry);
  if (frame.camera_pose) f.outcome = closure_.outcomes().back();
  position_of_[frame.id] = index;
  ++streamed_;
  if (f.match && f.match->registrations > 0) ++frames_verified_;
  if (f.match && f.match->reported && f.match->registration) {
    if (const auto it = position_of_.find(f.match->match); it != position_of_.end() && it->second != index)
      session_loops_.push_back({index, it->second, f.match->registration->pose, f.match->registration->information});
  }
  return f;
}

LoopFrame LoopPipeline::process(const PointCloud& cloud, FrameId id, double time,
                                const std::optional<Eigen::Matrix4d>& camera_pose,
                                const std::optional<Eigen::Matrix4d>& odometry) {
  std::optional<FrameGeometry> g;
  if (config_.closure.verify) g = closure_.prepare(cloud);
  return finish(streamed_, {0, id, time, camera_pose, odometry}, method_->describe(cloud), std::move(g));
}

namespace {

// One window of frames described and prepared by worker threads (started at construction,
// joined by wait(), which rethrows a worker's failure).
class DescribedWindow {
 public:
  DescribedWindow(const FrameSource& source, const std::vector<StreamedFrame>& frames, std::size_t w0, std::size_t w1,
                  std::size_t threads, const Method& method, const LoopClosure& closure, bool verify)
      : w0_(w0), desc_(w1 - w0), geom_(w1 - w0), next_(w0) {
    for (std::size_t t = 0; t < std::min(threads, w1 - w0); ++t) {
      pool_.emplace_back([&, w1, verify] {
        try {
          for (std::size_t i = next_++; i < w1; i = next_++) {
            const std::size_t at = frames[i].source_index;
            const PointCloud cloud = source.frame(at);
            // A method that pools over time (Locus) gets the recording's previous frames with
            // their poses, where the recording has poses.
            const int past = method.past_frames();
            desc_[i - w0_] = past > 0 && source.trajectory().size() > at
                                 ? method.describe_with_past(cloud, past_frames(source, at, past))
                                 : method.describe(cloud);
            if (verify) geom_[i - w0_] = closure.prepare(cloud);
          }
        } catch (...) {
          const std::lock_guard<std::mutex> lock(fail_mutex_);
          failure_ = std::current_exception();
        }
      });
    }
  }
  ~DescribedWindow() { join(); }
  DescribedWindow(const DescribedWindow&) = delete;
  DescribedWindow& operator=(const DescribedWindow&) = delete;

  void wait() {
    join();
    if (failure_) std::rethrow_exception(failure_);
  }
  Descriptor& descriptor(std::size_t i) { return desc_[i - w0_]; }
  std::optional<FrameGeometry>& geometry(std::size_t i) { return geom_[i - w0_]; }

 private:
  void join() {
    for (auto& th : pool_)
      if (th.joinable()) th.join();
  }
  std::size_t w0_;
  std::vector<Descriptor> desc_;
  std::vector<std::optional<FrameGeometry>> geom_;
  std::atomic<std::size_t> next_;
  std::exception_ptr failure_;
  std::mutex fail_mutex_;
  std::vector<std::thread> pool_;
};

}  // namespace

void LoopPipeline::run(const FrameSource& source, const std::vector<StreamedFrame>& frames,
                       const std::function<void(const LoopFrame&)>& on_frame, const ProgressFn& progress) {
  // Windows of frames: the workers describe and prepare window k + 1 while this thread runs
  // window k through the map in order (verification, the one serial step, overlaps describe).
  const std::size_t threads = std::size_t(std::max(1, config_.threads));
  const std::size_t window = threads * 4, n = frames.size(), first = streamed_;
  const bool verify = config_.closure.verify;
  auto start = [&](std::size_t w0) {
    return std::make_unique<DescribedWindow>(source, frames, w0, std::min(n, w0 + window), threads, *method_, closure_,
                                             verify);
  };
  std::unique_ptr<DescribedWindow> current = n ? start(0) : nullptr;
  for (std::size_t w0 = 0; w0 < n; w0 += window) {
    const std::size_t w1 = std::min(n, w0 + window);
    current->wait();
    std::unique_ptr<DescribedWindow> ahead = w1 < n ? start(w1) : nullptr;
    for (std::size_t i = w0; i < w1; ++i) {
      const LoopFrame f = finish(first + i, frames[i], std::move(current->descriptor(i)), std::move(current->geometry(i)));
      current->geometry(i).reset();
      if (on_frame) on_frame(f);
    }
    if (progress) progress(w1, n, "");
    current = std::move(ahead);
  }
}

PoseGraph LoopPipeline::with_session_loops(PoseGraph g) const {
  for (const auto& l : session_loops_) g.edges.push_back({l.match, l.query, l.pose, l.information, true});
  return g;
}

std::string loop_csv_header(bool verify, bool with_yaw) {
  std::string h = with_yaw ? "query_frame,match_frame,distance,yaw_deg" : "query_frame,match_frame,distance";
  if (verify) {
    h += ",x,y,z,qx,qy,qz,qw,fitness,rmse,query_time,match_time";
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) h += ",i" + std::to_string(r) + std::to_string(c);
  }
  return h + "\n";
}

std::string loop_csv_line(const LoopFrame& f, bool verify, bool with_yaw) {
  if (!f.match || !f.match->reported) return {};
  const LoopMatch& m = *f.match;
  std::ostringstream line;
  line.precision(6);
  line << m.query << ',' << m.match << ',' << m.distance;
  if (with_yaw) {
    line << ',';
    if (m.yaw) line << *m.yaw * kDegPerRad;
  }
  if (verify && m.registration) {
    const auto& r = *m.registration;
    const Eigen::Quaterniond q(Eigen::Matrix3d(r.pose.topLeftCorner<3, 3>()));
    line.precision(9);
    line << ',' << r.pose(0, 3) << ',' << r.pose(1, 3) << ',' << r.pose(2, 3) << ',' << q.x() << ',' << q.y() << ','
         << q.z() << ',' << q.w() << ',' << r.fitness << ',' << r.rmse << ',' << f.frame.time << ',' << m.match_time;
    line.precision(6);
    for (int rr = 0; rr < 6; ++rr)
      for (int c = rr; c < 6; ++c) line << ',' << r.information(rr, c);
  }
  line << '\n';
  return line.str();
}

std::string registrations_csv_header() {
  return "query_frame,match_frame,distance,search_score,fitness,rmse,constraint,accepted,offset_m,true_distance_m,"
         "error_m,error_deg,coarse_fitness,hypotheses,initial_fitness,check_fitness,consistent,predicted\n";
}

std::string registrations_csv_lines(const LoopFrame& f, const LoopPipeline& pipeline) {
  if (!f.match) return {};
  const auto& pose = f.frame.camera_pose;
  std::string out;
  for (const auto& tr : f.match->tried) {
    const auto e = pipeline.closure().database().entry(tr.index);
    const auto& rg = tr.registration;
    std::ostringstream line;
    line.precision(6);
    line << f.match->query << ',' << tr.frame << ',' << tr.distance << ',' << rg.search_score << ',' << rg.fitness
         << ',' << rg.rmse << ',' << rg.constraint << ',' << int(rg.accepted) << ',' << sensor_offset(rg.pose);
    if (pose && e.pose) {
      const LoopPoseError pe =
          loop_pose_error(true_loop_pose(*e.pose, *pose, pipeline.config().closure.lidar_to_pose), rg.pose);
      line << ',' << (Eigen::Vector2d((*pose)(0, 3), (*pose)(2, 3)) - Eigen::Vector2d((*e.pose)(0, 3), (*e.pose)(2, 3))).norm()
           << ',' << pe.planar_m << ',' << pe.yaw_deg;
    } else {
      line << ",,,";
    }
    line << ',' << rg.coarse_fitness << ',' << rg.hypotheses << ',' << rg.initial_fitness << ',' << rg.check_fitness
         << ',' << int(tr.consistent) << ',' << int(tr.predicted) << '\n';
    out += line.str();
  }
  return out;
}

std::string frames_csv_header() {
  return "frame,nearest_m,reported,match_frame,match_m,error_m,error_deg,correct,verify_cpu_ms\n";
}

std::string frames_csv_line(const LoopFrame& f) {
  if (!f.outcome) return {};
  const LoopOutcome& o = *f.outcome;
  std::ostringstream line;
  line.precision(6);
  const bool reported = std::isfinite(o.distance);
  line << f.frame.id << ',' << o.nearest_m << ',' << int(reported) << ',';
  if (reported && f.match) line << f.match->match;
  line << ',' << o.match_m << ',' << o.error_m << ',' << o.error_deg << ',' << int(o.correct) << ','
       << (f.match ? 1e3 * f.match->verify_cpu_seconds : 0.0) << '\n';
  return line.str();
}

}  // namespace dsc
