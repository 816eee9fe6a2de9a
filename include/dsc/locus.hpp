#pragma once
// Locus (Vidanapathirana et al., "Locus: LiDAR-based Place Recognition using Spatiotemporal
// Higher-Order Pooling", ICRA 2021): the stages around its learned per-segment descriptor.
//
//   segments     ground removal + Euclidean clustering (as SegMap)       segment_cloud()
//   features     one d-vector per segment (SegMap's CNN in the original: not part of this file)
//   spatial      each segment's feature pooled over its k nearest segments  spatial_pool()
//   temporal     pooled over its correspondences in the previous frames     temporal_pool()
//   global       second-order (max of outer products) pooling, power         global_descriptor()
//                Euclidean transform, row then whole L2 normalisation -> d x d (4096 for d = 64)
//
// LocusMethod ("locus-sp", below) puts them together with a trained segment network (a small
// SegMap-style 3-D CNN on each segment's voxel grid; models/locus.md); LocusTemporalMethod
// ("locus") adds the temporal pooling over the previous frames of the sequence, with the same
// network. Every function is deterministic and thread-safe.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::locus {

struct SegmentationConfig {
  double max_range = 50.0;     // points farther than this in x-y are dropped (m)
  // Ground removal: x-y cells of ground_cell metres; a point whose height above the lowest point
  // of its cell is below ground_height is ground.
  double ground_cell = 2.0;
  double ground_height = 0.3;
  // Points are merged into voxels of this size (their centroid) before clustering.
  double voxel = 0.2;
  // Euclidean clustering: two voxel centroids at most `tolerance` apart are connected.
  double tolerance = 0.5;
  int min_voxels = 20;         // smaller clusters are dropped
  int max_voxels = 10000;      // larger ones too (a facade seen whole is not a segment)

  void validate() const;       // throws dsc::Error (BadInput) on a non-positive size or count
};

struct Segment {
  std::vector<Eigen::Vector3f> points;  // the cluster's voxel centroids, in voxel key order
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // their mean
};

// true where a point is ground (non-finite points and points beyond max_range: false).
std::vector<bool> ground_mask(const PointCloud& cloud, const SegmentationConfig& config = {});

// Exact Euclidean clustering: points i and j share a cluster iff a chain of points joins them
// with every step at most `tolerance` long. Cluster ids 0, 1, ... in the order of each
// cluster's first point.
std::vector<int> euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance);

// Ground removal, voxel merging, clustering, size filter. Segments are ordered by their first
// voxel in (x, y, z) key order, so the result does not depend on the order of the points (up to
// float rounding of the voxel centroids).
std::vector<Segment> segment_cloud(const PointCloud& cloud, const SegmentationConfig& config = {});

// Features are n x d (one row per segment).
using Features = Eigen::MatrixXf;

// Spatial pooling: row i = sum over the k segments nearest to segment i by centroid distance
// (itself excluded; ties: lower index) of w_j f_j, w_j = softmax_j(-beta * |f_i - f_j|).
// Throws dsc::Error when there are not more than k segments.
Features spatial_pool(const Features& features, const std::vector<Eigen::Vector3f>& centroids, int k = 7,
                      double beta = 0.1);

// Temporal pooling. past[n] are the features of frame t - n - 1 and links[n][s] the segment of
// frame t - n - 1 that segment s of frame t - n corresponds to (-1: none). Row s = f_s + sum
// over its chain of correspondences (followed until the first -1 or the last frame) of w_p f_p,
// w_p = softmax_p(-beta * |f_s - f_p|).
Features temporal_pool(const Features& features, const std::vector<Features>& past,
                       const std::vector<std::vector<int>>& links, double beta = 0.1);

// The segment of the previous frame each current segment corresponds to (-1: none): among the
// `feature_k` nearest previous segments in feature space, those whose centroid lies within
// `radius` of the current centroid moved into the previous frame (current_to_previous); of
// these the nearest centroid (ties: nearer feature, then lower index).
std::vector<int> match_previous(const Features& features, const std::vector<Eigen::Vector3f>& centroids,
                                const Features& previous_features,
                                const std::vector<Eigen::Vector3f>& previous_centroids,
                                const Eigen::Isometry3f& current_to_previous, int feature_k = 5,
                                double radius = 2.0);

// The temporal pooling's settings (the public code's values).
struct TemporalConfig {
  int frames = 3;           // previous frames pooled over (the original's n_frames_max)
  int feature_k = 5;        // match_previous: candidates among the nearest previous features
  double radius = 2.0;      // match_previous: ... whose centroid is within this (m)
  int min_segments = 7;     // a frame with fewer segments has no correspondence, from or to it

  void validate() const;    // throws dsc::Error (BadInput) naming the bad field
};

// One frame's segments as the pooling sees them: a feature row and a centroid (sensor frame) each.
struct FrameSegments {
  Features features;
  std::vector<Eigen::Vector3f> centroids;
};

// The correspondence chain for temporal_pool: links[n][s] is the segment of past[n] (frame
// t - n - 1) that segment s of frame t - n (current for n = 0, else past[n - 1]) corresponds to,
// by match_previous with the frames' relative pose; past_poses[n] is past[n]'s sensor pose in the
// current frame (maps its points into the current frame). All -1 from or to a frame with fewer
// than config.min_segments segments.
std::vector<std::vector<int>> temporal_links(const FrameSegments& current, const std::vector<FrameSegments>& past,
                                             const std::vector<Eigen::Isometry3f>& past_poses,
                                             const TemporalConfig& config = {});

// Second-order pooling: M(a, b) = max over segments i of f_i(a) g_i(b) (d x d).
Eigen::MatrixXf second_order_pool(const Features& f, const Features& g);

// Power Euclidean transform: U diag(s^alpha) V^T from the SVD M = U diag(s) V^T.
Eigen::MatrixXf power_euclidean(const Eigen::MatrixXf& m, double alpha = 0.5);

// The Locus descriptor from the segment features f and their pooled features g (spatial for
// Locus-SP, (spatial + temporal) / 2 for Locus): power_euclidean(second_order_pool(f, g)),
// each row L2-normalised, then the whole, flattened row-major (d * d values). Rows of zero norm
// stay zero.
std::vector<float> global_descriptor(const Features& f, const Features& g, double alpha = 0.5);

// ---------------------------------------------------------------------------------------------
// The segment network and the method.
struct LocusConfig {
  static constexpr std::uint32_t kFormatVersion = 1;
  SegmentationConfig segmentation;
  // A segment's voxel grid: grid_x x grid_y x grid_z cells (each a multiple of 4) in the
  // segment's own frame: x along its principal horizontal axis (sign: third moment >= 0), y
  // across, z up from its lowest point. Cell sizes: the extent over the cell count, at least
  // min_cell metres. Value: 1 where a voxel centroid of the segment falls, else 0.
  int grid_x = 16, grid_y = 16, grid_z = 8;
  double min_cell = 0.2;
  // Network: conv 3x3x3 (1 -> conv1) ReLU, max-pool 2, conv 3x3x3 (conv1 -> conv2) ReLU,
  // max-pool 2, FC (flattened + the 3 extents / 10 m) -> hidden ReLU, FC -> feature_dim, L2
  // normalisation.
  int conv1 = 8, conv2 = 16, hidden = 128, feature_dim = 64;
  // Descriptor: spatial pooling over spatial_k neighbours (weights softmax(-pooling_beta * d)),
  // the power Euclidean transform with power_alpha. A scan with fewer than spatial_k + 1
  // segments has no descriptor (Descriptor::aux = {0}: it matches nothing, similarity -2).
  int spatial_k = 7;
  double pooling_beta = 0.1;
  double power_alpha = 0.5;

  void validate() const;  // throws dsc::Error (BadInput) naming the bad field
  int flat_size() const { return conv2 * (grid_x / 4) * (grid_y / 4) * (grid_z / 4) + 3; }
};

// The network's input of one segment: the grid, z-major ([z][y][x], grid_z*grid_y*grid_x
// values), and the extents (x, y, z in the segment's frame, metres).
struct SegmentInput {
  std::vector<float> grid;
  std::array<float, 3> extent{};
};
SegmentInput segment_input(const Segment& segment, const LocusConfig& config = {});

// One weight tensor (row-major; conv weights [out, in, z, y, x] as LibTorch's Conv3d).
struct LocusTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;
};
// The tensors of a network of `config`, in file order: conv1.weight/bias, conv2.weight/bias,
// fc1.weight/bias, fc2.weight/bias.
std::vector<std::pair<std::string, std::vector<std::int64_t>>> locus_tensor_shapes(const LocusConfig& config);

class LocusMethod : public Method {
 public:
  // Throws dsc::Error when the tensors do not fit the configuration.
  LocusMethod(LocusConfig config, std::vector<LocusTensor> tensors);
  // He-uniform weights, zero biases, from `seed` (SplitMix64): an untrained network.
  static LocusMethod random_init(std::uint64_t seed, const LocusConfig& config = {});
  // The model file (magic "DSCLOCUS", the container of docs/model.md): throws dsc::Error naming
  // the file when it is missing, truncated, corrupt or does not fit its configuration.
  static LocusMethod load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;
  // $DSC_LOCUS_MODEL when set, else models/locus.dscm as dsc::model_path finds it.
  static std::filesystem::path default_model_path();

  std::string name() const override { return "locus-sp"; }
  // 1 x feature_dim^2 (4096) unit vector, key == values, aux = {1}; a scan with too few
  // segments: zeros, aux = {0}.
  Descriptor describe(const PointCloud& cloud) const override;
  // -L2 distance; -2 (the farthest two unit vectors can be) when either scan has no descriptor.
  double similarity(const Descriptor& a, const Descriptor& b) const override;

  // The unit feature of each segment input (rows in order).
  Features segment_features(const std::vector<SegmentInput>& inputs) const;
  // The global descriptor of segments already cut (empty when there are too few).
  std::vector<float> describe_segments(const std::vector<Segment>& segments) const;

  const LocusConfig& config() const noexcept { return config_; }
  const std::vector<LocusTensor>& tensors() const noexcept { return tensors_; }

  // A frame's segments through the network (empty features when it has none).
  FrameSegments frame_segments(const std::vector<Segment>& segments) const;

 private:
  LocusConfig config_;
  std::vector<LocusTensor> tensors_;
};

// Locus with temporal pooling ("locus"): the segment features f of LocusMethod, g = (spatial_pool(f)
// + temporal_pool(f, past features, temporal_links(...))) / 2, then global_descriptor(f, g), as
// the public code's 'spatiotemporal' mode. describe() alone has no previous frame (the temporal
// feature is then f itself); describe_with_past() is given them by the caller that streams the
// sequence, with their poses from the sequence's trajectory.
class LocusTemporalMethod : public LocusMethod {
 public:
  explicit LocusTemporalMethod(LocusMethod segments, TemporalConfig temporal = {});

  std::string name() const override { return "locus"; }
  int past_frames() const override { return temporal_.frames; }
  Descriptor describe(const PointCloud& cloud) const override;
  // Uses the first temporal.frames of `past`.
  Descriptor describe_with_past(const PointCloud& cloud, const std::vector<PastFrame>& past) const override;

  // The global descriptor of segments already cut (empty when the current frame has too few):
  // past[n] is frame t - n - 1, past_poses[n] its pose in the current frame.
  std::vector<float> describe_segments_with_past(const std::vector<Segment>& current,
                                                 const std::vector<std::vector<Segment>>& past,
                                                 const std::vector<Eigen::Isometry3f>& past_poses) const;

  const TemporalConfig& temporal() const noexcept { return temporal_; }

 private:
  TemporalConfig temporal_;
};

}  // namespace dsc::locus
