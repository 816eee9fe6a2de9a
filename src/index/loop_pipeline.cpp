#include "dsc/loop_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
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

// Worker threads of run(): they describe and prepare the stream's frames in order, at most
// `lookahead` frames ahead of the frame the map is at, and run side tasks (LoopClosure's
// preparation of the next frames' candidates) before describing further. take(i) waits for
// frame i and rethrows a worker's failure.
class FrameWorkers {
 public:
  FrameWorkers(const FrameSource& source, const std::vector<StreamedFrame>& frames, std::size_t threads,
               std::size_t lookahead, const Method& method, const LoopClosure& closure, bool verify)
      : source_(source), frames_(frames), method_(method), closure_(closure), verify_(verify),
        lookahead_(std::max<std::size_t>(1, lookahead)), slots_(frames.size()) {
    for (std::size_t t = 0; t < std::max<std::size_t>(1, threads); ++t) pool_.emplace_back([this] { work(); });
  }
  // Stops describing; side tasks already queued still run (their results are waited for).
  ~FrameWorkers() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& th : pool_) th.join();
  }
  FrameWorkers(const FrameWorkers&) = delete;
  FrameWorkers& operator=(const FrameWorkers&) = delete;

  struct Slot {
    Descriptor descriptor;
    std::optional<FrameGeometry> geometry;
    bool ready = false;
  };
  // Frame i's descriptor and geometry (moved out), once described.
  Slot take(std::size_t i) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return slots_[i].ready || failure_; });
    if (failure_) std::rethrow_exception(failure_);
    Slot s = std::move(slots_[i]);
    taken_ = i + 1;
    lock.unlock();
    wake_.notify_all();
    return s;
  }
  // Frame i's descriptor where it is described and not yet taken, else nullptr (for a look ahead).
  const Descriptor* peek(std::size_t i) {
    const std::lock_guard<std::mutex> lock(mutex_);
    return i < slots_.size() && i >= taken_ && slots_[i].ready ? &slots_[i].descriptor : nullptr;
  }
  void run_elsewhere(std::function<void()> task) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      tasks_.push_back(std::move(task));
    }
    wake_.notify_one();
  }

 private:
  void work() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] {
        return !tasks_.empty() || stop_ || (next_ < frames_.size() && next_ < taken_ + lookahead_ && !failure_);
      });
      if (!tasks_.empty()) {
        std::function<void()> task = std::move(tasks_.front());
        tasks_.pop_front();
        lock.unlock();
        task();  // reports its own failure (a promise)
        lock.lock();
        continue;
      }
      if (stop_) return;
      const std::size_t i = next_++;
      lock.unlock();
      Slot s;
      std::exception_ptr failure;
      try {
        const std::size_t at = frames_[i].source_index;
        const PointCloud cloud = source_.frame(at);
        // A method that pools over time (Locus) gets the recording's previous frames with
        // their poses, where the recording has poses.
        const int past = method_.past_frames();
        s.descriptor = past > 0 && source_.trajectory().size() > at
                           ? method_.describe_with_past(cloud, past_frames(source_, at, past))
                           : method_.describe(cloud);
        if (verify_) s.geometry = closure_.prepare(cloud);
        s.ready = true;
      } catch (...) {
        failure = std::current_exception();
      }
      lock.lock();
      if (failure) {
        if (!failure_) failure_ = failure;
      } else {
        slots_[i] = std::move(s);
      }
      done_.notify_all();
    }
  }

  const FrameSource& source_;
  const std::vector<StreamedFrame>& frames_;
  const Method& method_;
  const LoopClosure& closure_;
  const bool verify_;
  const std::size_t lookahead_;
  std::vector<Slot> slots_;
  std::deque<std::function<void()>> tasks_;
  std::size_t next_ = 0, taken_ = 0;
  bool stop_ = false;
  std::exception_ptr failure_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> pool_;
};

}  // namespace

void LoopPipeline::run(const FrameSource& source, const std::vector<StreamedFrame>& frames,
                       const std::function<void(const LoopFrame&)>& on_frame, const ProgressFn& progress) {
  // The workers describe and prepare up to `lookahead` frames ahead while this thread runs each
  // frame through the map in order (verification, the one serial step, overlaps describe). Two
  // frames ahead, it ranks that frame's candidates and has the workers prepare their scans.
  const std::size_t threads = std::size_t(std::max(1, config_.threads));
  const std::size_t n = frames.size(), first = streamed_, report = threads * 4, ahead = 2;
  const bool verify = config_.closure.verify;
  FrameWorkers workers(source, frames, threads, threads * 8, *method_, closure_, verify);
  const LoopClosure::Executor elsewhere = [&](std::function<void()> task) { workers.run_elsewhere(std::move(task)); };
  for (std::size_t i = 0; i < n; ++i) {
    FrameWorkers::Slot s = workers.take(i);
    const LoopFrame f = finish(first + i, frames[i], std::move(s.descriptor), std::move(s.geometry));
    if (on_frame) on_frame(f);
    if (verify && i + ahead < n)
      if (const Descriptor* d = workers.peek(i + ahead))
        closure_.look_ahead(*d, frames[i + ahead].id, frames[i + ahead].time, elsewhere);
    if (progress && ((i + 1) % report == 0 || i + 1 == n)) progress(i + 1, n, "");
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
