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
// No place-recognition method is made from these alone: without a trained segment descriptor
// there is no Locus (docs/baselines.md). Every function is deterministic and thread-safe.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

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

// Second-order pooling: M(a, b) = max over segments i of f_i(a) g_i(b) (d x d).
Eigen::MatrixXf second_order_pool(const Features& f, const Features& g);

// Power Euclidean transform: U diag(s^alpha) V^T from the SVD M = U diag(s) V^T.
Eigen::MatrixXf power_euclidean(const Eigen::MatrixXf& m, double alpha = 0.5);

// The Locus descriptor from the segment features f and their pooled features g (spatial for
// Locus-SP, (spatial + temporal) / 2 for Locus): power_euclidean(second_order_pool(f, g)),
// each row L2-normalised, then the whole, flattened row-major (d * d values). Rows of zero norm
// stay zero.
std::vector<float> global_descriptor(const Features& f, const Features& g, double alpha = 0.5);

}  // namespace dsc::locus
