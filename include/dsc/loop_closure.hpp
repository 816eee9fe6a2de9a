#pragma once
// Online loop closure on top of the place database: each frame's descriptor first queries the map
// (frames at least `exclude_seconds` older), then joins it. With `verify`, the best candidates
// are registered against the query scan (dsc/registration.hpp) and only an accepted registration
// is a loop, with its relative pose. `dsc loop` is this plus a frame source, worker threads for
// describe() and prepare(), CSV / g2o output and the pose graph.
//
//   dsc::LoopClosure lc(method, {});                       // or with a loaded map: continue it
//   for (...) if (auto m = lc.process(method->describe(cloud), id, t, pose); m && m->reported) ...
//   // verified: cfg.verify = true, and per frame lc.process(d, id, t, pose, lc.prepare(cloud))
//   lc.summary();                                          // precision / recall where poses exist
#include <cstddef>
#include <functional>
#include <future>
#include <limits>
#include <list>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "dsc/database.hpp"
#include "dsc/method.hpp"
#include "dsc/registration.hpp"

namespace dsc {

struct LoopClosureConfig {
  // Only frames at least this much older than the query are candidates (the paper's 30 s rule:
  // the frames just driven through are always similar and never a loop).
  double exclude_seconds = 30.0;
  // A best match is reported when its distance is <= threshold. Distance: key L2 for methods whose
  // key is final (M2DP, DSC compared by L2 alone), -similarity for re-ranking ones (Scan Context:
  // its cosine distance; DSC with its yaw signatures weighed in, the shipped model's default).
  // Default: no threshold. Without verify every frame's best match is reported (useful to choose
  // a threshold from the summary). With verify it is an optional gate: only candidates within it
  // are registered; by default the best verify_candidates of every frame are, since a descriptor
  // distance calibrated on one sensor or world hides true revisits on another
  // (docs/loop_closure.md), and the registration's evidence decides.
  double threshold = std::numeric_limits<double>::infinity();
  // Ground truth of the place-recognition summary (and of `revisit` frames): a match is at the
  // same place when the two camera positions (Trajectory::ground_xz, camera x-z) are closer than
  // this (the papers' 3 m). It never enters acceptance.
  double positive_distance_m = 3.0;
  // Ground truth of a verified loop: correct when its relative pose is within these of the true
  // one, in the ground plane (x-y translation of the error, and yaw): a loop is a constraint, and
  // KITTI's ground truth is up to ~1 m off in height at revisits. `lidar_to_pose` is the
  // calibration of the poses given to process() (KITTI's Tr: LiDAR -> camera 0; identity when
  // they are LiDAR poses).
  double pose_tolerance_m = 0.5;
  double pose_tolerance_deg = 2.0;
  Eigen::Matrix4d lidar_to_pose = Eigen::Matrix4d::Identity();

  // Geometric verification: the best `verify_candidates` candidates (by the method's ranking,
  // those within `threshold`) are verified in order (dsc::verify_scans: initial pose search,
  // ICP, acceptance); the first accepted one is the loop. A frame is reported only with an
  // accepted registration. Needs each frame's geometry (prepare()); candidates stored without it
  // are never accepted.
  bool verify = false;
  int verify_candidates = 3;
  // Threads verifying a frame's candidates: 1 verifies them one after another on the calling
  // thread; n > 1 verifies up to n at once (the same loops, the same registrations, sooner; the
  // candidates after an accepted one in its batch cost CPU for nothing).
  int verify_threads = 1;
  // Loop tracking: for this many frames after a frame's verified loop to map frame j, the map
  // frames next to j (the next one in the direction the matches move, j itself, the previous
  // one) are verified first, before the descriptor's candidates: a revisit continues, also
  // where the place is seen too far to the side for the descriptor to rank it. 0: off. Chosen
  // on the validation drives (docs/experiments.md): 5.
  int track_frames = 5;
  // Loop tracking from the predicted pose: a tracked candidate is registered first from the pose
  // the last loop predicts for it through the odometry, O(m)^-1 O(m_last) Z_last O(q_last)^-1
  // O(q); the initial pose search runs only where that registration is not accepted. Needs the
  // odometry of the frames involved (else the search alone, as without it).
  bool track_prediction = true;
  // Pairwise consistency, as PCM (Mangelson et al., ICRA 2018) checks loops in pairs through the
  // odometry: an accepted registration is compared with the loops of the previous
  // `consistency_seconds` of queries through the odometry given to process() (a map loaded at
  // construction: its entries' poses). Loops a and b agree when b's relative pose as a predicts it
  // (a's loop carried along the two stretches, match a -> match b and query a -> query b) is within
  // consistency_m + consistency_drift x the stretches' length, and consistency_deg, of b's own
  // registration. A registration that disagrees with at least `consistency_margin` more of them
  // than it agrees with is no loop: the next candidate is verified. Frames without odometry, and
  // pairs whose matches lie one in the map given at construction and one in this stream, are not
  // compared. 0 s: off. Tolerances: twice a correct loop's (0.5 m, 2 deg) and twice the drift of
  // a LiDAR odometry (~1 % of the distance); docs/experiments.md.
  double consistency_seconds = 10.0;
  double consistency_m = 1.0;
  double consistency_deg = 4.0;
  double consistency_drift = 0.02;
  int consistency_margin = 2;
  RegistrationConfig registration;
  // A query's scan is made ready for registration (normals, dsc/registration.hpp) once for all
  // its candidates, and the prepared scans of this many map frames are kept between queries,
  // the most recently used ones: a frame that is a candidate of several queries is prepared
  // once. About 70 kB a KITTI-size frame; 0 keeps none. Results do not depend on it.
  std::size_t prepared_cache = 256;
};

struct LoopMatch {
  FrameId query = 0;
  FrameId match = 0;
  std::size_t match_index = 0;  // database index of the match
  double distance = 0.0;
  double match_time = 0.0;
  // radians: the method's estimate (Method::relative_yaw), else the yaw method's
  std::optional<double> yaw;
  bool reported = false;        // distance <= threshold (and, with verify, registration accepted)
  // With verify: the registration of this candidate (the accepted one, else the best-ranked
  // candidate's), pose = the query scan's pose in the match scan's LiDAR frame.
  std::optional<RegistrationResult> registration;
  int registrations = 0;        // candidates verified for this frame
  double verify_cpu_seconds = 0.0;  // CPU time of verifying this frame's candidates (up to the accepted one)
  struct Tried {
    FrameId frame = 0;
    std::size_t index = 0;
    double distance = 0.0;
    RegistrationResult registration;
    // false: accepted by the registration but dropped by the pairwise consistency check
    bool consistent = true;
    // registered from the pose the last loop predicts (track_prediction), not the pose search
    bool predicted = false;
  };
  std::vector<Tried> tried;     // every candidate registered, in order (for tuning thresholds)
};

// What verification keeps of a frame: its prepared scan and, where the method gives no yaw, the
// yaw method's descriptor of the scan (for the initial yaw).
struct FrameGeometry {
  Scan scan;
  Descriptor yaw;
  // The scan made ready for registration (its normals), where prepare() made it (with verify):
  // on the worker threads that call prepare(), not on the one that verifies. Not stored in the
  // map; a frame without it is made ready at its first candidate. Results are the same.
  PreparedScan prepared;
};

// One frame with a pose, for the summary.
struct LoopOutcome {
  double distance = std::numeric_limits<double>::infinity();  // reported match (inf: none)
  // Without verify: the match lies within positive_distance_m. With verify: the loop's relative
  // pose is within pose_tolerance_m / pose_tolerance_deg of the truth.
  bool correct = false;
  bool has_revisit = false;  // some candidate frame (old enough, with a pose) lies within positive_distance_m
  FrameId frame = 0;
  // Camera x-z distance to the nearest candidate frame with a pose (inf: none), and of the match.
  double nearest_m = std::numeric_limits<double>::infinity();
  double match_m = std::numeric_limits<double>::quiet_NaN();
  // A verified loop's pose error against the truth (NaN without one): ground-plane translation
  // (m) and yaw (degrees), and the full translation (m).
  double error_m = std::numeric_limits<double>::quiet_NaN();
  double error_deg = std::numeric_limits<double>::quiet_NaN();
  double error_3d_m = std::numeric_limits<double>::quiet_NaN();
};

struct LoopSummary {
  std::size_t frames = 0;     // frames with a pose
  std::size_t revisits = 0;   // of them, frames that had a true revisit among their candidates
  std::size_t reported = 0;   // reported matches (distance <= threshold; with verify: loops)
  std::size_t correct = 0;    // reported and correct
  std::size_t correct_at_revisits = 0;  // reported and correct at frames with a revisit
  std::size_t wrong() const { return reported - correct; }
  double precision() const { return reported ? double(correct) / double(reported) : 0.0; }
  double recall() const { return revisits ? double(correct_at_revisits) / double(revisits) : 0.0; }
  // The best F1 over every threshold, and the threshold reaching it.
  double best_f1 = 0.0, best_threshold = 0.0, best_precision = 0.0, best_recall = 0.0;
};

// The error of a loop's estimated relative pose against the true one (E = truth^-1 estimate):
// its ground-plane translation, full translation and yaw.
struct LoopPoseError {
  double planar_m = 0.0, translation_m = 0.0, yaw_deg = 0.0;
};
LoopPoseError loop_pose_error(const Eigen::Matrix4d& truth, const Eigen::Matrix4d& estimate);
// The true relative pose of a loop (the query's LiDAR in the match's LiDAR frame) from the two
// frames' ground-truth poses in the frame `lidar_to_pose` maps to (KITTI's camera 0 with Tr).
Eigen::Matrix4d true_loop_pose(const Eigen::Matrix4d& match_pose, const Eigen::Matrix4d& query_pose,
                               const Eigen::Matrix4d& lidar_to_pose);

// Precision/recall of `outcomes` at `threshold`, and the best F1 over all thresholds
// (recall = correct / frames with a revisit).
LoopSummary summarise_loops(const std::vector<LoopOutcome>& outcomes, double threshold);

class LoopClosure {
 public:
  // Starts an empty map (its dimension is the first key's), or continues `map`. Entries of a
  // continued map keep what they were saved with: re-ranking methods need the full descriptor
  // in their payload (process() stores it), poses are used by the summary.
  // `yaw_method` gives the reported yaw estimate (LoopMatch::yaw) where `method` has none (M2DP):
  // e.g. a Scan Context on the two scans. Verification does not need one: its initial pose search
  // covers every yaw.
  LoopClosure(MethodPtr method, LoopClosureConfig config, std::optional<Database> map = std::nullopt,
              MethodPtr yaw_method = nullptr);

  // The geometry a frame keeps for verification, with verify its scan made ready for
  // registration too (thread-safe: may run on worker threads).
  FrameGeometry prepare(const PointCloud& cloud) const;

  // Queries the map with `d` at `time`, then adds it as frame `id`. Returns the best match where
  // the map has a candidate. Throws dsc::Error if the key's dimension differs from the map's.
  // `camera_pose`: the frame's ground truth (the summary; stored in the map). With verify,
  // `geometry` is the frame's prepare() (without it the frame neither verifies nor can be
  // verified against later), and `odometry` its LiDAR pose from the odometry (one frame of
  // reference for the stream) for the pairwise consistency check (none: not checked).
  std::optional<LoopMatch> process(Descriptor d, FrameId id, double time,
                                   const std::optional<Eigen::Matrix4d>& camera_pose = std::nullopt,
                                   std::optional<FrameGeometry> geometry = std::nullopt,
                                   const std::optional<Eigen::Matrix4d>& odometry = std::nullopt);

  // Looking ahead (LoopPipeline::run): ranks the map's candidates for a later frame `id` (its
  // descriptor `d`, time `time`) now and has `run_elsewhere` (e.g. a worker thread) prepare the
  // registration scans of those not cached yet, so that process() of that frame finds them made.
  // process() reuses the ranking where no frame joining the map since could be a candidate of
  // that frame (it joined within exclude_seconds of it), else ranks again: the results are those
  // without looking ahead.
  using Executor = std::function<void(std::function<void()>)>;
  void look_ahead(const Descriptor& d, FrameId id, double time, const Executor& run_elsewhere);

  bool has_map() const noexcept { return db_.has_value(); }
  const Database& database() const;  // throws before the first frame of an empty start
  const std::vector<LoopOutcome>& outcomes() const noexcept { return outcomes_; }
  LoopSummary summary() const { return summarise_loops(outcomes_, config_.threshold); }
  const LoopClosureConfig& config() const noexcept { return config_; }
  // Registrations run and the seconds they took (wall clock, and CPU time of the calling thread:
  // with RegistrationConfig::threads = 1 the work itself, whatever else loads the machine), over
  // all frames, the candidates' scan preparation included where this thread made it (look_ahead
  // has it made elsewhere: LoopPipeline::run's workers).
  std::size_t registrations() const noexcept { return registrations_; }
  // Registrations run ahead beside an accepted one (verify_threads > 1) and discarded; their CPU
  // is in registration_cpu_seconds().
  std::size_t speculative_registrations() const noexcept { return speculative_registrations_; }
  // Accepted registrations the pairwise consistency check dropped (consistency_seconds).
  std::size_t inconsistent_registrations() const noexcept { return inconsistent_; }
  double registration_seconds() const noexcept { return registration_seconds_; }
  double registration_cpu_seconds() const noexcept { return registration_cpu_seconds_; }

  // Largest frame id / time in the map (for continuing ids and times); nullopt when empty.
  std::optional<FrameId> last_frame() const;
  std::optional<double> last_time() const;

 private:
  std::optional<FrameGeometry> stored_geometry(std::size_t index) const;
  // The ground truth of frame `id`'s result `out` (before the frame joins the map).
  LoopOutcome outcome(FrameId id, double time, const Eigen::Matrix4d& camera_pose,
                      const std::optional<LoopMatch>& out) const;
  // The prepared scan of map entry `index` (from the cache, else made from its stored geometry
  // and cached); empty where the entry has no geometry.
  PreparedScan prepared_entry(std::size_t index);

  MethodPtr method_;
  MethodPtr yaw_method_;
  RetrievalTraits traits_;
  LoopClosureConfig config_;
  std::optional<Database> db_;
  std::vector<Descriptor> stored_;  // by database index, for re-ranking methods
  std::unordered_map<FrameId, std::size_t> index_of_;
  std::vector<double> time_;
  std::vector<Eigen::Vector2d> xz_;
  std::vector<bool> has_pose_;
  std::vector<Eigen::Matrix4d> pose_;  // camera poses (identity where has_pose_ is false)
  std::vector<LoopOutcome> outcomes_;
  // Loop tracking: the last verified loop's match (database index), frames since, direction.
  std::optional<std::size_t> track_match_;
  int track_age_ = 0;
  int track_direction_ = 1;
  // Whether the method's descriptors with a yaw part (aux) give a relative yaw: asked of the
  // first such descriptor, the same for every one after it.
  std::optional<bool> aux_gives_yaw_;
  bool aux_gives_yaw(const Descriptor& d);
  // Pairwise consistency: the loops of the recent queries (query and match database indices,
  // the loop's pose, the query's time), each map entry's odometry (a LiDAR pose) and its distance
  // along the odometry from the first entry, and how many entries the map had at construction.
  struct RecentLoop {
    std::size_t query = 0, match = 0;
    Eigen::Matrix4d pose;
    double time = 0.0;
  };
  std::vector<RecentLoop> recent_loops_;
  std::optional<RecentLoop> last_loop_;  // the last loop with odometry, for track_prediction
  std::vector<Eigen::Matrix4d> odometry_;
  std::vector<bool> has_odometry_;
  std::vector<double> path_;
  std::size_t initial_size_ = 0;
  std::size_t inconsistent_ = 0;
  // Loop `a` carried along the odometry to the query with odometry `odometry` and map entry
  // `match`: the pose a predicts for that loop, O(match)^-1 O(a.match) Z_a O(a.query)^-1 O(query).
  Eigen::Matrix4d carried(const RecentLoop& a, std::size_t match, const Eigen::Matrix4d& odometry) const;
  // The path_ of the next entry, with odometry `odometry`.
  double path_after(const std::optional<Eigen::Matrix4d>& odometry) const;
  // Whether `pose` as a loop of the query (at `time`, odometry `odometry`, path `path`) to map
  // entry `match` passes the pairwise consistency check.
  bool consistent_loop(std::size_t match, const Eigen::Matrix4d& pose, double time, const Eigen::Matrix4d& odometry,
                       double path) const;
  std::size_t registrations_ = 0, speculative_registrations_ = 0;
  double registration_seconds_ = 0.0, registration_cpu_seconds_ = 0.0;
  // Candidates of frames ahead (look_ahead): their ranking, and the scans being prepared
  // elsewhere (taken into the cache when used or when the frame they were for has passed).
  struct Ahead {
    FrameId id = 0;
    double time = 0.0;
    std::size_t map_size = 0;  // the map's size when ranked
    std::vector<Ranked> ranked;
  };
  std::vector<Ahead> ahead_;
  struct Pending {
    std::shared_future<PreparedScan> scan;
    double time = 0.0;  // of the frame it was prepared for
  };
  std::unordered_map<std::size_t, Pending> pending_;
  void keep_prepared(std::size_t index, PreparedScan p);
  // The method's similarity of `d` to map frame `f`'s stored descriptor (re-ranking methods).
  double stored_similarity(const Descriptor& d, FrameId f) const;
  // The map's candidates for descriptor `d` at `time`, best first (process()'s ranking).
  std::vector<Ranked> rank(const Descriptor& d, double time) const;
  // Whether every entry from `from` on joined the map within exclude_seconds of `time`.
  bool joined_after_window(std::size_t from, double time) const;
  void collect_pending(double time);
  // Least recently used first.
  std::list<std::size_t> cache_order_;
  std::unordered_map<std::size_t, std::pair<PreparedScan, std::list<std::size_t>::iterator>> cache_;
};

// A descriptor as database payload and back (rows, cols, |values|, |aux|, values, aux).
std::vector<float> pack_descriptor(const Descriptor& d);
Descriptor unpack_descriptor(const std::vector<float>& payload, const float* key, std::size_t dim);

// The payload of a loop-closure map entry: the descriptor (re-ranking methods) and the frame
// geometry (verification). Without geometry it is pack_descriptor()'s layout (maps saved without
// verification read unchanged); with it: -1, |descriptor pack|, descriptor pack, |scan|, scan
// (x y z per point), |yaw pack|, yaw pack, |yaw key|, yaw key.
std::vector<float> pack_entry(const Descriptor* d, const FrameGeometry* geometry);
struct UnpackedEntry {
  std::optional<Descriptor> descriptor;  // where one was packed
  std::optional<FrameGeometry> geometry;
};
UnpackedEntry unpack_entry(const std::vector<float>& payload, const float* key, std::size_t dim);

}  // namespace dsc
