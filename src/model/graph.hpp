#pragma once
// The torch-free half of the DSC network input: from segment features to the node features and
// the two static kNN graphs (nanoflann). Used by inference (fast path), by collate() (training)
// and by the trainer's feature cache.
#include <cstdint>
#include <string>
#include <vector>

#include "dsc/dsc_method.hpp"
#include "dsc/features.hpp"
#include "stage_clock.hpp"

namespace dsc::model {

// One scan as a graph. Nodes are the valid segments (mask == 1) in increasing segment order.
struct GraphInput {
  int num_nodes = 0;
  int k_euclidean = 0;
  int k_eigen = 0;
  std::vector<std::int32_t> segment;  // num_nodes: segment index of each node
  std::vector<float> euclidean;       // num_nodes x 3: centroid / Lmax (x, y, z)
  std::vector<float> eigen;           // num_nodes x 3: transformed eigenvalues (config.eigen_transform)
  // num_nodes x k: node indices (0..num_nodes-1) of the k nearest nodes, nearest first, the node
  // itself first; in the space of `euclidean` resp. `eigen`. Padded by repeating the last found
  // neighbour when num_nodes < k.
  std::vector<std::int32_t> knn_euclidean;
  std::vector<std::int32_t> knn_eigen;
  // num_nodes with config.has_max_height() (else empty): the segment's max_z / max_height_unit,
  // the Euclidean branch's 4th input (not a kNN coordinate).
  std::vector<float> height;
};

// The eigenvalue-branch features of one segment (3 floats) from its eigenvalues (l1 >= l2 >= l3).
void transform_eigenvalues(const float* lambda, EigenTransform t, float log_epsilon, float* out);

// kNN lists (node itself first) over n points of dimension 3 (row-major), k per node, exact
// (nanoflann kd-tree, leaf size 24). Throws dsc::Error (Internal) on non-finite input.
// (A uniform-grid search was tried: no faster on a scan's ~600 nodes, slower in eigen space.)
std::vector<std::int32_t> knn_graph(const std::vector<float>& points, int n, int k);

// LayoutReadout::Fourier: a Fourier magnitude is sqrt(re^2 + im^2 + kFourierEpsilon), which keeps
// the gradient finite at a zero coefficient (the torch path and FastNet use the same value).
constexpr float kFourierEpsilon = 1e-12f;
// LayoutReadout::FourierPhase: the relative phase term p = a conj(b) of two rings is read out as
// p / sqrt(sqrt(|p|^2 + kPhaseEpsilon)): of the magnitudes' scale (sqrt(|a| |b|)), and with a
// gradient bounded by 1 / kPhaseEpsilon^(1/4) = 10 where p vanishes.
constexpr float kPhaseEpsilon = 1e-4f;

// The layout cell (NetworkConfig::layout_*) of a node whose Euclidean feature is (x, y, .), i.e.
// centroid / Lmax: sector * layout_rings + ring, sector = floor(azimuth / (2 pi / layout_sectors))
// with the azimuth in [0, 2 pi) from the x axis, ring = floor(r * layout_rings) clamped to the
// last band. Computed in double from the floats, so the torch and fast paths agree bit for bit.
// Throws dsc::Error (Internal) on a non-finite centroid.
// Requires config.has_layout().
int layout_cell(float x, float y, const NetworkConfig& config);

// Valid nodes, their features and both kNN graphs. The features must come from the same
// segmentation as config.features (Ns x Nr), else dsc::Error. With a clock, the stages' times
// are added to it ("node features", "knn euclidean", "knn eigen").
GraphInput build_graph(const SegmentFeatures& features, const NetworkConfig& config, StageClock* clock = nullptr);

// NetworkConfig as JSON (the model file's "config" entry; every field, names as in the struct,
// eigen_transform as "raw" | "log" | "ratios", euclidean_frame as "sensor" | "polar"; a file without
// euclidean_frame predates it and is "sensor"). from_json fills absent fields with the defaults
// and throws dsc::Error on a malformed document or an invalid configuration.
std::string config_to_json(const NetworkConfig& config);
NetworkConfig config_from_json(const std::string& json);

}  // namespace dsc::model
