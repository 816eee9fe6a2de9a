#pragma once
// SGPR (Kong et al., "Semantic Graph Based Place Recognition for 3D Point Clouds", IROS 2020):
// a scan becomes a graph of semantic instances, and a graph similarity network scores a pair.
//
//   graph      per node class, the labelled points are merged into voxels and cut by Euclidean
//              clustering (each class its own tolerance and minimum size); each cluster is a node
//              (class, centroid)                                               semantic_graph()
//   network    two dynamic EdgeConv branches (DGCNN) of three layers each, one on the centroids,
//              one on the one-hot classes, with k-nearest-neighbour edges in each layer's input;
//              their last layers concatenated and mixed by a 1x1 layer -> node embeddings;
//              attention pooling -> one graph embedding                        embed()
//   score      neural tensor network of the two embeddings, FC, sigmoid: in [0, 1]   pair_score()
//
// SgprMethod ("sgpr") is a pairwise method: its descriptor is the graph and its embedding, and
// similarity() runs the scoring head on the pair. The embedding is also the descriptor's key, but
// only to index a map: RetrievalTraits::candidates is "all", so every candidate is scored by the
// network. Inference is plain Eigen (no LibTorch). Every function is deterministic and thread-safe.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "dsc/method.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::sgpr {

// SGPR's 12 node classes: car, truck, other-vehicle, sidewalk, other-ground, building, fence,
// vegetation, trunk, terrain, pole, traffic-sign (SemanticKITTI evaluation classes 1, 4, 5, 11-19).
// Road and parking are not nodes, nor are persons and two-wheelers.
constexpr int kNodeClasses = 12;
// The node class (0..11) of a raw SemanticKITTI id (moving-* as their class); -1: not a node.
int node_class(std::uint16_t raw_label) noexcept;
// The SemanticKITTI name of a node class ("car", ..., "traffic-sign").
const char* node_class_name(int node_class) noexcept;

struct GraphConfig {
  // Euclidean clustering tolerance (m) and minimum cluster size (points) of each node class,
  // SGPR's values: vehicles and fences 0.5 m, the large surfaces 2 m, trunks, poles and signs 0.2 m;
  // 300 points for sidewalk, other-ground, building, terrain, 200 for vegetation, 50 for trunks
  // and signs, 100 for the rest.
  std::array<double, kNodeClasses> tolerance{0.5, 0.5, 0.5, 2.0, 2.0, 2.0, 0.5, 2.0, 0.2, 2.0, 0.2, 0.2};
  std::array<int, kNodeClasses> min_points{100, 100, 100, 300, 300, 300, 100, 200, 50, 300, 100, 50};
  double max_range = 200.0;      // points farther from the sensor (x-y-z) are dropped (m)
  int max_points = 50000;        // larger clusters are dropped (as PCL's extraction with that limit)
  // Before clustering, a class's points are merged into voxels of tolerance * voxel_fraction;
  // the voxel centroids are clustered (a point's count still counts towards min_points).
  double voxel_fraction = 0.25;
  // At most this many nodes: the nearest to the sensor are kept. The network pads to this size.
  int max_nodes = 100;

  void validate() const;  // throws dsc::Error (BadInput) naming the bad field
};

struct Node {
  int cls = 0;                                         // node class 0..11
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // mean of the cluster's points (LiDAR frame)
  int points = 0;                                      // points in the cluster
};

// The nodes of a labelled scan, ordered by class, then by distance of the centroid from the
// sensor (x-y-z norm), then by x, y, z. Throws dsc::Error when a non-empty cloud has no labels.
std::vector<Node> semantic_graph(const PointCloud& cloud, const GraphConfig& config = {});

// The network's input: max_nodes rows (x, y, z, one-hot class); rows past the nodes are zero
// (SGPR's padding). Nodes beyond max_nodes are an error (semantic_graph never gives them).
Eigen::MatrixXf node_input(const std::vector<Node>& nodes, int max_nodes);

// The k nearest rows of each row of x (itself included, squared L2; ties: lower index):
// rows() x k indices, row-major. Throws when k > rows.
std::vector<int> knn(const Eigen::MatrixXf& x, int k);

// One EdgeConv layer with its batch norm folded in: out_i = max over the k nearest j of x_i
// (knn(x, k)) of LeakyReLU_0.2(W [x_j - x_i; x_i] + b). W is out x 2C (row-major), b out.
Eigen::MatrixXf edge_conv(const Eigen::MatrixXf& x, const std::vector<float>& w, const std::vector<float>& b, int k);

// SimGNN's attention pooling: c = tanh(mean_i(u_i W)), a_i = sigmoid(u_i . c), out = sum_i a_i u_i.
Eigen::VectorXf attention_pool(const Eigen::MatrixXf& u, const Eigen::MatrixXf& w);

struct SgprConfig {
  static constexpr std::uint32_t kFormatVersion = 1;
  GraphConfig graph;
  int k = 10;                     // neighbours of every EdgeConv layer
  int filters1 = 64, filters2 = 64, filters3 = 32;
  int tensor_neurons = 16, bottleneck = 16;

  void validate() const;  // throws dsc::Error (BadInput) naming the bad field
};

struct SgprTensor {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> data;
};
// The tensors of a network of `config`, in file order: geo1..3, sem1..3 and end (EdgeConv and
// 1x1 layers with folded batch norm: .weight out x in, .bias), att.weight (f3 x f3),
// ntn.weight (f3 x f3 x tensor_neurons), ntn.block (tensor_neurons x 2 f3), ntn.bias,
// fc1.weight / .bias (bottleneck x tensor_neurons), score.weight / .bias (1 x bottleneck).
std::vector<std::pair<std::string, std::vector<std::int64_t>>> sgpr_tensor_shapes(const SgprConfig& config);

class SgprMethod : public Method {
 public:
  // Throws dsc::Error when the tensors do not fit the configuration.
  SgprMethod(SgprConfig config, std::vector<SgprTensor> tensors);
  // Xavier-uniform weights, zero biases, from `seed` (SplitMix64): an untrained network.
  static SgprMethod random_init(std::uint64_t seed, const SgprConfig& config = {});
  // The model file (magic "DSCSGPR1", the tensor container of docs/model.md): throws dsc::Error
  // naming the file when it is missing, truncated, corrupt or does not fit its configuration.
  static SgprMethod load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;
  // $DSC_SGPR_MODEL when set, else models/sgpr.dscm as dsc::model_path finds it.
  static std::filesystem::path default_model_path();

  std::string name() const override { return "sgpr"; }
  // values: max_nodes x 4 (class, x, y, z; rows past the nodes: class -1, zeros); key: the graph
  // embedding (filters3 values); aux: {node count}.
  Descriptor describe(const PointCloud& cloud) const override;
  // The mean of pair_score in both orders, in [0, 1] (symmetric).
  double similarity(const Descriptor& a, const Descriptor& b) const override;
  // A pairwise method: the key indexes a map, the network scores every candidate.
  RetrievalTraits retrieval() const override { return {false, RetrievalTraits::kAllCandidates}; }

  // The graph embedding of nodes (node_input, both branches, end layer, attention pooling).
  Eigen::VectorXf embed(const std::vector<Node>& nodes) const;
  // The score head on two embeddings, this order: sigmoid(fc2(relu(fc1(NTN(e1, e2))))).
  double pair_score(const Eigen::VectorXf& e1, const Eigen::VectorXf& e2) const;
  // The network's score of two graphs (embed both, similarity's mean of both orders).
  double graph_similarity(const std::vector<Node>& a, const std::vector<Node>& b) const;

  const SgprConfig& config() const noexcept { return config_; }
  const std::vector<SgprTensor>& tensors() const noexcept { return tensors_; }

 private:
  const SgprTensor& tensor(std::size_t i) const { return tensors_[i]; }
  SgprConfig config_;
  std::vector<SgprTensor> tensors_;
};

}  // namespace dsc::sgpr
