#pragma once
// Training of the DSC network (paper, Sec. III-C): cached segment features, tuples of query /
// positives / negatives / other negative, the lazy quadruplet loss, augmentation and the trainer.
// Torch-free: the network and the loss live behind this API in src/train and src/model.
//
// The flow:  FrameSource --(once, cached on disk)--> SequenceFeatures --> TrainingSet (tuples)
//            --> augment --> network --> lazy quadruplet loss --> Adam --> model file.
// Features are all the network needs, so training never reads or simulates a scan again.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/dsc_method.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/features.hpp"
#include "dsc/frame_source.hpp"
#include "dsc/pointnetvlad.hpp"
#include "dsc/progress.hpp"

namespace dsc::train {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Data: segment features of every frame of one sequence, with the ground truth training needs.

struct SequenceFeatures {
  std::string name;                       // e.g. "sim-09"
  std::vector<SegmentFeatures> frames;    // one per frame
  std::vector<Eigen::Vector2d> positions; // camera-0 x and z of each frame (the protocol's plane)
  std::vector<double> times;              // seconds (0.1 s steps where the source has none)

  std::size_t size() const noexcept { return frames.size(); }
};

// The cache key names everything the features depend on: the source id (which should include a
// simulator seed and version), the feature config and the number of frames.
std::string feature_cache_key(const std::string& source_id, const FeatureConfig& config,
                              std::size_t num_frames);
// "<cache_dir>/<sanitised source id>-<16 hex digits of a hash of the key>.dscf"
fs::path feature_cache_path(const fs::path& cache_dir, const std::string& source_id,
                            const std::string& key);

// Binary file: magic "DSCFEAT1", version, key, Ns, Nr, frame count, then per frame x, z, time
// and its valid segments only (index, centroid, eigenvalues, count: 32 bytes each). Segments
// with mask 0 are stored as zeros. Written atomically.
void save_features(const fs::path& path, const SequenceFeatures& seq, const std::string& key);
// Throws dsc::Error naming the file when it is truncated, not a feature file, or (when
// expected_key is not empty) was made with another key.
SequenceFeatures load_features(const fs::path& path, const std::string& expected_key = {});

// Features of every frame of `source`, from the cache when a file with the same key exists,
// computed with `threads` threads and written to the cache otherwise. cache_dir empty: no cache.
// `only` (ascending, not empty): compute just these frames; the others get an all-zero mask
// (validation needs a few hundred frames of a sequence). The subset is part of the key.
SequenceFeatures cached_features(const FrameSource& source, const std::string& source_id,
                                 const FeatureConfig& config, const fs::path& cache_dir,
                                 int threads = 2, const ProgressFn& progress = {},
                                 const std::vector<std::uint32_t>& only = {});

// Several passes over the same place as ONE sequence (frames of pass 0, then pass 1, ...):
// positions and times are kept as they are (not shifted apart, unlike eval::ConcatSource), so a
// frame of one pass is a positive of the frames of another pass near it. Throws when two passes
// have a different grid (Ns, Nr) or positions / times are missing.
SequenceFeatures join_passes(const std::vector<SequenceFeatures>& passes, const std::string& name);

// PointNetVLAD's training data: the prepared network input (pointnetvlad_input) of every frame.
struct SequencePoints {
  std::string name;
  int num_points = 0;                     // per frame
  std::vector<float> points;              // frames x num_points x 3
  std::vector<Eigen::Vector2d> positions; // as SequenceFeatures
  std::vector<double> times;

  std::size_t size() const noexcept { return positions.size(); }
  const float* frame(std::size_t i) const { return points.data() + i * 3 * static_cast<std::size_t>(num_points); }
};

std::string point_cache_key(const std::string& source_id, const PointNetVladInput& input, std::size_t num_frames);
// "<cache_dir>/<sanitised source id>-<16 hex digits>.dscp"
fs::path point_cache_path(const fs::path& cache_dir, const std::string& source_id, const std::string& key);
// Binary file: magic "DSCPTS01", key, name, points per frame, frame count, then per frame x, z,
// time and its num_points x 3 floats. Written atomically.
void save_points(const fs::path& path, const SequencePoints& seq, const std::string& key);
// Throws dsc::Error naming the file when it is truncated, not a point cache, or (expected_key not
// empty) was made with another key.
SequencePoints load_points(const fs::path& path, const std::string& expected_key = {});
// As cached_features, for the prepared points (frames outside `only` are all zeros).
SequencePoints cached_points(const FrameSource& source, const std::string& source_id, const PointNetVladInput& input,
                             const fs::path& cache_dir, int threads = 2, const ProgressFn& progress = {},
                             const std::vector<std::uint32_t>& only = {});
// The same frames as SequenceFeatures without segments (empty SegmentFeatures), for TrainingSet
// and the validation pairs, which read positions and times only.
SequenceFeatures ground_truth_only(const SequencePoints& seq);
// join_passes for prepared points.
SequencePoints join_point_passes(const std::vector<SequencePoints>& passes, const std::string& name);

// ---------------------------------------------------------------------------------------------
// Tuples.

struct TupleConfig {
  double positive_distance = 3.0;   // m, camera x-z: the protocol's positive threshold
  double negative_distance = 20.0;  // m: the protocol's negative threshold
  // Positives must be at least this many frames away from the query (1: any other frame). With
  // ~1 m between frames a larger gap would leave most queries of 01/03/04/10 without positives.
  int min_positive_gap = 1;
  // Positives must also be at least this many seconds from the query (0: off). 30 = the
  // evaluation's time rule: only revisits count, e.g. the frames of another simulated pass
  // (join_passes); frames left without a positive are no queries (they still serve as negatives).
  double positive_min_time_s = 0.0;
  int num_positives = 2;            // P (PointNetVLAD: 2)
  int num_negatives = 6;            // N (PointNetVLAD: 18; fewer here for CPU)
  int hard_negatives = 3;           // of the N, mined from the descriptor table (rest random)
  // Near negatives: after the hard ones, up to this many of the N are drawn from the query's own
  // sequence at a ground distance in (negative_distance, near_negative_max] (20-50 m: the same
  // street a few seconds ahead or behind, or a revisit pass there); the rest stay random. Random
  // negatives are almost always far away, yet 84 of the 88 false positives of the shipped model
  // on 06 lie 20-50 m from their query (docs/training.md, near negatives). 0: off.
  int near_negatives = 0;
  double near_negative_max = 50.0;  // m
  // Frames of different sequences are negatives of each other (the training drives are disjoint).
  bool cross_sequence_negatives = true;
};

struct FrameRef {
  int seq = 0;
  int frame = 0;
  bool operator==(const FrameRef& o) const noexcept { return seq == o.seq && frame == o.frame; }
};

struct Tuple {
  FrameRef query;
  std::vector<FrameRef> positives;  // P
  std::vector<FrameRef> negatives;  // N
  FrameRef other;                   // neg*: a negative of the query and of every negative
};

// The ground-truth relations between the training frames.
class TrainingSet {
 public:
  TrainingSet(const std::vector<SequenceFeatures>* sequences, const TupleConfig& config);

  const std::vector<SequenceFeatures>& sequences() const { return *sequences_; }
  const TupleConfig& config() const { return config_; }
  std::size_t num_frames() const { return frames_.size(); }
  const FrameRef& frame(std::size_t global) const { return frames_.at(global); }
  std::size_t global_index(const FrameRef& r) const;
  const SegmentFeatures& features(const FrameRef& r) const;

  // Frames with at least one positive: the possible queries (global indices).
  const std::vector<std::size_t>& queries() const { return queries_; }
  const std::vector<std::size_t>& positives(std::size_t global) const { return positives_.at(global); }
  bool is_positive(const FrameRef& a, const FrameRef& b) const;
  bool is_negative(const FrameRef& a, const FrameRef& b) const;
  double distance(const FrameRef& a, const FrameRef& b) const;  // inf across sequences

  // A tuple for query `q`. `hard` are candidate hard negatives (global indices, best first,
  // already negatives of q); the first config.hard_negatives distinct ones are used and the
  // rest of the N are drawn uniformly from all negatives of q.
  Tuple make_tuple(std::size_t q, const std::vector<std::size_t>& hard, std::mt19937_64& rng) const;

 private:
  FrameRef random_negative(const FrameRef& q, std::mt19937_64& rng,
                           const std::vector<FrameRef>& also_far_from) const;

  const std::vector<SequenceFeatures>* sequences_;
  TupleConfig config_;
  std::vector<FrameRef> frames_;
  std::vector<std::size_t> offsets_;  // first global index of each sequence
  std::vector<std::vector<std::size_t>> positives_;
  std::vector<std::size_t> queries_;
};

// ---------------------------------------------------------------------------------------------
// Augmentation on segment features (cheap; eigenvalues are invariant to all of it).

struct AugmentConfig {
  double yaw_probability = 1.0;        // rotate by a uniform yaw in [-yaw_max, yaw_max) with this probability
  // Half-width of the yaw draw (degrees). 180: any heading (the protocol's random rotation).
  // Smaller: heading jitter that keeps the layout (what a query rotated to the nearest of a few
  // yaw hypotheses still differs by: docs/model.md, yaw hypotheses).
  double yaw_max_deg = 180.0;
  double occlusion_probability = 0.5;  // drop the nodes in one random sector with this probability
  double occlusion_width_deg = 30.0;   // the protocol's occlusion: pi/6
  double jitter_sigma = 0.0;           // m, Gaussian noise added to valid centroids (0: off)
  // Segment dropout: with this probability, every valid node is dropped independently with a
  // rate drawn uniform in [0, dropout_max). A revisit at the same pose shares only 75-90 % of its
  // valid segments (parked and passing vehicles, sparse segments at the count threshold), not in
  // one sector: docs/training.md, segment dropout. 0: off (the default; runs before it existed).
  double dropout_probability = 0.0;
  double dropout_max = 0.25;
};

struct AugmentParams {
  double yaw = 0.0;              // radians applied (0 when not rotated)
  bool occluded = false;
  double occlusion_start = 0.0;  // radians, sector [start, start + width) of centroid azimuth
  int dropped = 0;               // nodes masked out (occlusion and dropout)
  double dropout_rate = 0.0;     // drawn rate when dropout applied, else 0
};

// Rotate the centroids about z by `yaw` (radians, counter-clockwise).
void rotate_yaw(SegmentFeatures& f, double yaw);
// Mask out the valid nodes whose centroid azimuth (after any rotation) lies in
// [start, start + width) (mod 2 pi); returns how many were dropped.
int occlude_sector(SegmentFeatures& f, double start, double width);
// Mask out each valid node independently with probability `rate`, from `seed`; returns how many
// were dropped.
int drop_segments(SegmentFeatures& f, double rate, std::uint64_t seed);
// Order: yaw, jitter, occlusion, dropout. Everything random is a function of `seed` alone; the
// dropout variables are drawn after the others, so enabling it keeps the other draws.
AugmentParams augment(SegmentFeatures& f, const AugmentConfig& config, std::uint64_t seed);

// Feature-level ablations (training and validation data alike; the shipped model uses none):
//  YawInvariant: every centroid (x, y, z) becomes (r, 0, z), r = sqrt(x^2 + y^2), so node
//    features, edge features and the Euclidean kNN graph are exactly invariant to yaw.
//  NoEigen: every eigenvalue triple becomes (1, 1, 1): the eigenvalue branch carries no
//    information (its kNN graph degenerates to ties).
// A network trained so must be evaluated on features transformed the same way.
enum class FeatureAblation { None, YawInvariant, NoEigen };
FeatureAblation feature_ablation_from_string(const std::string& s);  // "none" | "yaw-invariant" | "no-eigen"
void apply_ablation(SegmentFeatures& f, FeatureAblation a);
void apply_ablation(SequenceFeatures& seq, FeatureAblation a);

// A 64-bit mix of several values (SplitMix64 steps): the per-sample seeds of training, so that
// any epoch can be replayed from (seed, epoch, index) alone.
std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0, std::uint64_t d = 0);

// ---------------------------------------------------------------------------------------------
// Loss and trainer.

// Which positive distance enters the loss when a tuple has several positives.
enum class PositiveChoice {
  Closest,  // min_i |q - p_i| (PointNetVLAD's best positive; default)
  Mean,     // mean_i |q - p_i|
  First,    // |q - p_1| (the paper's single positive)
  Farthest, // max_i |q - p_i| (the hardest positive: F1max scores every positive pair)
};
const char* to_string(PositiveChoice c);
PositiveChoice positive_choice_from_string(const std::string& s);  // "closest" | "mean" | "first" | "farthest"

struct LossConfig {
  double alpha = 0.5;  // margin of the query-negative term (PointNetVLAD)
  double beta = 0.2;   // margin of the other-negative term (PointNetVLAD)
  PositiveChoice positive = PositiveChoice::Closest;
};

// Held-out revisits scored every epoch: pairs (eval ground truth) over `seq`'s frames.
struct ValidationSet {
  SequenceFeatures seq;
  std::vector<eval::Pair> pairs;
};
// Frames with at least one positive by the protocol (eval::generate_pairs + the time rule).
std::vector<std::uint32_t> revisit_queries(const Trajectory& trajectory, const eval::GroundTruthConfig& gt);
// The frames a validation set reads: the queries, every `db_stride`-th frame and every frame
// closer than the positive distance to a query (ascending).
std::vector<std::uint32_t> validation_frames(const Trajectory& trajectory, const eval::GroundTruthConfig& gt,
                                             const std::vector<std::uint32_t>& query_frames, int db_stride);
// Pairs (protocol + time rule, every negative kept) among validation_frames() whose query is one
// of `query_frames`. `seq` needs features of those frames only.
ValidationSet make_validation_set(SequenceFeatures seq, const eval::GroundTruthConfig& gt,
                                  const std::vector<std::uint32_t>& query_frames, int db_stride);
// The evaluation's own pairs (SSC's rule: every positive, gt.negatives_per_positive random
// negatives, then the time rule) over every `stride`-th frame: validation that scores the global
// threshold across all places, exactly as `dsc eval --pairs generated --stride N` does.
std::vector<eval::Pair> protocol_validation_pairs(const Trajectory& trajectory, const eval::GroundTruthConfig& gt,
                                                  int stride);
// A Trajectory with the positions and times of `seq` (identity rotations) for the eval code.
Trajectory to_trajectory(const SequenceFeatures& seq);

struct TrainConfig {
  NetworkConfig network;
  // The network of train_pointnetvlad (train() trains `network`).
  PointNetVladConfig pointnetvlad;
  TupleConfig tuples;
  AugmentConfig augment;
  LossConfig loss;

  int epochs = 10;
  int tuples_per_epoch = 256;   // queries drawn (without replacement) per epoch
  int tuples_per_step = 4;      // tuples in one batched forward/backward
  double learning_rate = 1e-3;  // Adam
  double final_lr_fraction = 0.1;  // cosine schedule from lr to lr * this over the epochs
  double weight_decay = 0.0;
  // Hard negative mining: at the start of every epoch >= hard_from_epoch the current network
  // describes the epoch's queries and `mining_pool` random training frames; each query's hardest
  // (closest in descriptor space) negatives in the pool fill TupleConfig::hard_negatives slots.
  int mining_pool = 512;
  int hard_from_epoch = 1;
  std::uint64_t seed = 1;
  int threads = 2;              // torch intra-op threads (OpenBLAS is forced to 1)
  // Stop after the epoch in which this much wall time (seconds, this run) is used; 0 = no limit.
  double time_budget_s = 0.0;
  // Stop after this many epochs in this invocation (0 = run to `epochs`); resume continues.
  // Not part of the run's identity, so an interrupted run resumes to the same result.
  int stop_after_epochs = 0;
  // Weight averaging (Polyak; SWA at epoch granularity): > 0 keeps the mean of the weights at the
  // end of each of the last N epochs (epochs - N + 1 .. epochs) in out_dir/average.dscm, validated
  // every epoch it changes (EpochStats::average_val_f1). 0: off. A run stopped early by the time
  // budget averages the epochs of the window it reached.
  int average_last = 0;
  fs::path out_dir;             // checkpoint/, best.dscm, last.dscm, [average.dscm,] train_log.csv, train_curve.png
  bool resume = false;          // continue from out_dir/checkpoint when present
};

struct EpochStats {
  int epoch = 0;             // 1-based
  double learning_rate = 0;
  double loss = 0;           // mean per-tuple loss of the epoch
  double active = 0;         // fraction of tuples with a non-zero loss
  double val_f1 = -1;        // F1max on the validation pairs (-1: no validation)
  double val_ep = -1;
  double seconds = 0;        // whole epoch (mining + steps + validation)
  double train_seconds = 0;  // steps only
  double mining_seconds = 0;
  double val_seconds = 0;
  double tuples_per_s = 0;   // tuples / train_seconds
  double prep_seconds = 0;      // of train_seconds: tuples, augmentation, graphs, collate
  double forward_seconds = 0;   // network forward + loss
  double backward_seconds = 0;  // backward + Adam step
  double mean_nodes = 0;        // valid nodes per scan fed to the network
  double average_val_f1 = -1;   // validation F1max of the weight average (-1: not averaging yet)
  int averaged = 0;             // epochs in the average after this one
};

struct TrainResult {
  std::vector<EpochStats> epochs;  // every epoch so far (resumed runs include earlier ones)
  int best_epoch = 0;              // by validation F1max (last epoch when no validation)
  double best_val_f1 = -1;
  fs::path best_model;             // out_dir/best.dscm
  fs::path last_model;             // out_dir/last.dscm
  fs::path average_model;          // out_dir/average.dscm (empty when average_last == 0)
};

// Trains from scratch (or resumes), writing checkpoints every epoch. `validation` may be null.
// Progress: done/total steps of the whole run, status "epoch e/E loss x.xxx n.n tuples/s".
TrainResult train(const TrainConfig& config, const std::vector<SequenceFeatures>& training,
                  const ValidationSet* validation, const ProgressFn& progress = {});

// PointNetVLAD: the same tuples, loss, schedule, mining, validation and output files as train()
// (models are PointNetVLAD files; checkpoints and resume are not kept: `resume` is refused), on
// prepared points. Augmentation: the yaw turns the points about z; the occlusion replaces the
// points in one sector by copies of random others (the count stays num_points); jitter and
// segment dropout do not apply. TrainConfig::network is not used.
struct PointValidationSet {
  SequencePoints seq;
  std::vector<eval::Pair> pairs;
};
TrainResult train_pointnetvlad(const TrainConfig& config, const std::vector<SequencePoints>& training,
                               const PointValidationSet* validation, const ProgressFn& progress = {});
eval::PairMetrics validate(const PointNetVladMethod& method, const PointValidationSet& validation);
// The point augmentation of train_pointnetvlad on one prepared input (num_points x 3), from `seed`.
AugmentParams augment_points(std::vector<float>& points, const AugmentConfig& config, std::uint64_t seed);

// Descriptors of frames with a model file (for validation and tools); 2 threads.
std::vector<std::vector<float>> describe_features(const DscMethod& method,
                                                  const std::vector<const SegmentFeatures*>& frames,
                                                  int threads = 2);

// Validation F1max / EP of `method` on `validation` (descriptors of the frames its pairs use).
eval::PairMetrics validate(const DscMethod& method, const ValidationSet& validation, int threads = 2);

// How far a descriptor moves when segments go missing: the mean L2 distance between the
// descriptor of each frame and that of the same frame with segments removed, either scattered
// (drop_segments at each rate) or in one wedge of each width (occlude_sector at a random
// azimuth). What dropout and occlusion augmentation teach (docs/training.md, segment dropout).
// Seeded per (seed, frame, variant).
struct RemovalSensitivity {
  std::vector<double> rates, wedges_deg;         // as asked
  std::vector<double> random_distance;           // mean over frames, one per rate
  std::vector<double> wedge_distance;            // one per wedge width
  std::size_t frames = 0;
};
RemovalSensitivity removal_sensitivity(const DscMethod& method, const std::vector<const SegmentFeatures*>& frames,
                                       const std::vector<double>& rates, const std::vector<double>& wedges_deg,
                                       std::uint64_t seed, int threads = 2);

}  // namespace dsc::train
