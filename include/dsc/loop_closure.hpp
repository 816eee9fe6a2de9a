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
  // With verify, only candidates within it are registered (the gate). Default: no threshold
  // (every frame's best match), useful to choose one from the summary; `dsc loop` verifying
  // uses the method's own (Method::loop_threshold: the shipped DSC model's file holds one).
  double threshold = std::numeric_limits<double>::infinity();
  // Ground truth of the summary: a match is correct when the two camera positions
  // (Trajectory::ground_xz, camera x-z) are closer than this (the papers' 3 m).
  double positive_distance_m = 3.0;

  // Geometric verification: the best `verify_candidates` candidates (by the method's ranking,
  // those within `threshold`) are registered in order; the first accepted one is the loop. A
  // frame is reported only with an accepted registration. Needs each frame's geometry
  // (prepare()); candidates stored without it are never accepted.
  bool verify = false;
  int verify_candidates = 3;
  // A candidate whose registration from the descriptor's yaw is rejected is registered once more
  // from that yaw turned by 180 degrees: a yaw signature (like Scan Context's column shift) can
  // match a street turned around. Only where the yaw comes from a descriptor. Off by default: on
  // the validation drives it found no loop more (docs/loop_closure.md).
  bool reverse_yaw = false;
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
  // radians: the method's (Method::relative_yaw), else the yaw method's; turned by 180 degrees
  // where the registration accepted started from the yaw turned around (reverse_yaw)
  std::optional<double> yaw;
  bool reported = false;        // distance <= threshold (and, with verify, registration accepted)
  // With verify: the registration of this candidate (the accepted one, else the best-ranked
  // candidate's), pose = the query scan's pose in the match scan's LiDAR frame.
  std::optional<RegistrationResult> registration;
  int registrations = 0;        // registrations run for this frame (a candidate tried from both yaws: 2)
  struct Tried {
    FrameId frame = 0;
    std::size_t index = 0;
    double distance = 0.0;
    RegistrationResult registration;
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
  double distance = std::numeric_limits<double>::infinity();  // best match (inf: none)
  bool correct = false;      // the best match lies within positive_distance_m
  bool has_revisit = false;  // some candidate frame (old enough, with a pose) lies within it
};

struct LoopSummary {
  std::size_t frames = 0;     // frames with a pose
  std::size_t revisits = 0;   // of them, frames that had a true revisit among their candidates
  std::size_t reported = 0;   // reported matches (distance <= threshold)
  std::size_t correct = 0;    // reported and correct
  double precision() const { return reported ? double(correct) / double(reported) : 0.0; }
  double recall() const { return revisits ? double(correct) / double(revisits) : 0.0; }
  // The best F1 over every threshold, and the threshold reaching it.
  double best_f1 = 0.0, best_threshold = 0.0, best_precision = 0.0, best_recall = 0.0;
};

// Precision/recall of `outcomes` at `threshold`, and the best F1 over all thresholds
// (recall = correct / frames with a revisit).
LoopSummary summarise_loops(const std::vector<LoopOutcome>& outcomes, double threshold);

class LoopClosure {
 public:
  // Starts an empty map (its dimension is the first key's), or continues `map`. Entries of a
  // continued map keep what they were saved with: re-ranking methods need the full descriptor
  // in their payload (process() stores it), poses are used by the summary.
  // `yaw_method` gives the initial yaw of a verification where `method` has none (M2DP): e.g. a
  // Scan Context on the two scans. Without either, registration starts from yaw 0.
  LoopClosure(MethodPtr method, LoopClosureConfig config, std::optional<Database> map = std::nullopt,
              MethodPtr yaw_method = nullptr);

  // The geometry a frame keeps for verification, with verify its scan made ready for
  // registration too (thread-safe: may run on worker threads).
  FrameGeometry prepare(const PointCloud& cloud) const;

  // Queries the map with `d` at `time`, then adds it as frame `id`. Returns the best match where
  // the map has a candidate. Throws dsc::Error if the key's dimension differs from the map's.
  // With verify, `geometry` is the frame's prepare() (without it the frame neither verifies nor
  // can be verified against later).
  std::optional<LoopMatch> process(Descriptor d, FrameId id, double time,
                                   const std::optional<Eigen::Matrix4d>& camera_pose = std::nullopt,
                                   std::optional<FrameGeometry> geometry = std::nullopt);

  bool has_map() const noexcept { return db_.has_value(); }
  const Database& database() const;  // throws before the first frame of an empty start
  const std::vector<LoopOutcome>& outcomes() const noexcept { return outcomes_; }
  LoopSummary summary() const { return summarise_loops(outcomes_, config_.threshold); }
  const LoopClosureConfig& config() const noexcept { return config_; }
  // Registrations run and the seconds they took (wall clock, and CPU time of the calling thread:
  // with RegistrationConfig::threads = 1 the work itself, whatever else loads the machine), over
  // all frames, the candidates' scan preparation included.
  std::size_t registrations() const noexcept { return registrations_; }
  double registration_seconds() const noexcept { return registration_seconds_; }
  double registration_cpu_seconds() const noexcept { return registration_cpu_seconds_; }

  // Largest frame id / time in the map (for continuing ids and times); nullopt when empty.
  std::optional<FrameId> last_frame() const;
  std::optional<double> last_time() const;

 private:
  std::optional<FrameGeometry> stored_geometry(std::size_t index) const;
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
  std::vector<LoopOutcome> outcomes_;
  std::size_t registrations_ = 0;
  double registration_seconds_ = 0.0, registration_cpu_seconds_ = 0.0;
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
