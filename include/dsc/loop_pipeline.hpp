#pragma once
// The loop pipeline: source -> describe -> candidates -> verification -> loops -> pose graph, as
// one object that `dsc loop` and Python's `LoopClosure` both drive (like KISS-ICP's pipeline: a
// config struct of plain defaults, the modules owned by value).
//
//   dsc::LoopPipeline p(method, {});                         // cfg.closure.verify = true: verified loops
//   for (...) if (const auto f = p.process(cloud, id, time); f.match && f.match->reported) ...
//   // or a whole recording, describe() and prepare() on worker threads, the map in order:
//   p.run(source, dsc::stream_plan(source, {}), [&](const dsc::LoopFrame& f) { ... });
//   dsc::PoseGraph g = p.with_session_loops(dsc::odometry_graph(odometry, dsc::odometry_information(0.02, 0.001)));
//
// The CSV files of `dsc loop` are written from the same results (loop_csv_line, ...).
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "dsc/frame_source.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/pose_graph.hpp"
#include "dsc/progress.hpp"

namespace dsc {

struct LoopPipelineConfig {
  LoopClosureConfig closure;  // candidates, verification, ground truth (loop_closure.hpp)
  int threads = 2;            // describe() / prepare() worker threads of run()
};

// One frame to stream: which frame of the source, its id, time, ground-truth camera pose and
// its LiDAR pose from the odometry (for the loops' pairwise consistency check; LoopClosureConfig).
struct StreamedFrame {
  std::size_t source_index = 0;
  FrameId id = 0;
  double time = 0.0;
  std::optional<Eigen::Matrix4d> camera_pose;
  std::optional<Eigen::Matrix4d> odometry;
};

// Which frames run() streams and how they are named: every `stride`-th of the first
// `max_frames` (0: all); ids frame_offset + the recording's own frame numbers (a sparse KITTI
// folder's file numbers, `original_index`); times the source's + time_offset (0.1 s a frame
// where it has none); camera poses `truth` (one per source frame) where given.
struct StreamOptions {
  std::size_t stride = 1;
  std::size_t max_frames = 0;
  std::int64_t frame_offset = 0;
  double time_offset = 0.0;
  const std::vector<std::size_t>* original_index = nullptr;
  const std::vector<Eigen::Matrix4d>* truth = nullptr;
};
std::vector<StreamedFrame> stream_plan(const FrameSource& source, const StreamOptions& options);

// One processed frame.
struct LoopFrame {
  std::size_t index = 0;  // position in the stream (0, 1, ...)
  StreamedFrame frame;
  std::optional<LoopMatch> match;  // the best candidate (reported: a loop), where the map had one
  std::optional<LoopOutcome> outcome;  // its ground truth, where the frame has a camera pose
};

// A verified loop between two frames of this pipeline's stream (stream positions).
struct SessionLoop {
  std::size_t query = 0, match = 0;
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  Information6 information = Information6::Zero();
};

class LoopPipeline {
 public:
  // Starts an empty map or continues `map` (LoopClosure's arguments).
  LoopPipeline(MethodPtr method, LoopPipelineConfig config, std::optional<Database> map = std::nullopt,
               MethodPtr yaw_method = nullptr);

  // Describes and prepares `cloud`, queries the map, joins it. A method that pools over the
  // previous frames (Method::past_frames() > 0) describes `cloud` alone here; run() gives it the
  // source's previous frames.
  LoopFrame process(const PointCloud& cloud, FrameId id, double time,
                    const std::optional<Eigen::Matrix4d>& camera_pose = std::nullopt,
                    const std::optional<Eigen::Matrix4d>& odometry = std::nullopt);
  // Streams `frames` of `source` in order: describe() and prepare() run up to 8 frames a
  // thread ahead on worker threads, which also prepare the map scans of the frame two ahead's
  // candidates (LoopClosure::look_ahead); the map sees each frame at its turn (the results are
  // those of process() frame by frame). `on_frame` gets every frame; progress is reported every
  // 4 frames a thread.
  void run(const FrameSource& source, const std::vector<StreamedFrame>& frames,
           const std::function<void(const LoopFrame&)>& on_frame, const ProgressFn& progress = {});

  // Verified loops whose both frames this pipeline streamed, in order.
  const std::vector<SessionLoop>& session_loops() const noexcept { return session_loops_; }
  // `graph` (an odometry graph of the streamed frames, vertex i = stream position i: e.g.
  // dsc::odometry_graph) with the session loops added as loop edges.
  PoseGraph with_session_loops(PoseGraph graph) const;

  const LoopClosure& closure() const noexcept { return closure_; }
  const LoopPipelineConfig& config() const noexcept { return config_; }
  std::size_t frames() const noexcept { return streamed_; }
  std::size_t frames_verified() const noexcept { return frames_verified_; }  // frames with a candidate verified
  // Whether the method estimates a relative yaw (known after the first frame).
  bool method_gives_yaw() const noexcept { return method_yaw_; }

 private:
  LoopFrame finish(std::size_t index, const StreamedFrame& frame, Descriptor d, std::optional<FrameGeometry> g);

  MethodPtr method_;
  LoopPipelineConfig config_;
  LoopClosure closure_;
  std::vector<SessionLoop> session_loops_;
  std::unordered_map<FrameId, std::size_t> position_of_;  // this stream's frames: id -> position
  std::size_t streamed_ = 0, frames_verified_ = 0;
  bool method_yaw_ = false;
};

// The CSV of verified loops (`dsc loop --out`): one line a reported loop,
//   query_frame,match_frame,distance,yaw_deg,x,y,z,qx,qy,qz,qw,fitness,rmse,query_time,match_time,i00..i55
// (with_yaw: the yaw_deg column; without verify only the first three or four columns).
std::string loop_csv_header(bool verify, bool with_yaw);
std::string loop_csv_line(const LoopFrame& f, bool verify, bool with_yaw);
// Every candidate verified (`--registrations-out`), with its ground truth where both frames have
// a camera pose (`pipeline` gives the map's poses and the calibration).
std::string registrations_csv_header();
std::string registrations_csv_lines(const LoopFrame& f, const LoopPipeline& pipeline);
// Every frame with ground truth (`--frames-out`): nearest older frame, the loop, its pose error.
std::string frames_csv_header();
std::string frames_csv_line(const LoopFrame& f);

}  // namespace dsc
