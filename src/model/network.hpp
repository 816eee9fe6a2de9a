#pragma once
// The DSC network in LibTorch (internal header: src/model and src/train only).
//
// Training (batched, autograd):
//   dsc::model::DscNet net(config);
//   net->reset_parameters(seed);                       // deterministic from the seed
//   auto batch = dsc::model::collate(graphs);          // graphs: std::vector<GraphInput>
//   torch::Tensor d = net->forward(batch);             // [B, output_dim], unit rows, with grad
//   ... optimiser over net->parameters() ...
//   dsc::model::save_network("model.dscm", *net);       // atomic; DscMethod::load reads it
//   dsc::DscMethod m = dsc::model::make_method(*net);  // snapshot for evaluation via Method
//
// There is no BatchNorm / dropout, so train() and eval() modes compute the same function (the
// module still honours them for future layers). Parameters are registered in a fixed order
// (euclidean layers, eigen layers, netvlad, layout when on, fc): named_parameters() is the file
// order.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "dsc/dsc_method.hpp"
#include "graph.hpp"

namespace dsc::model {

// A padded batch of B graphs with N nodes each (N = the largest num_nodes, or pad_to).
struct GraphBatch {
  torch::Tensor euclidean;      // [B, N, 3] float32 (0 on padded nodes)
  torch::Tensor eigen;          // [B, N, 3] float32
  torch::Tensor height;         // [B, N, 1] float32 when the graphs carry heights, else undefined
  torch::Tensor mask;           // [B, N] bool, true on valid nodes
  torch::Tensor knn_euclidean;  // [B, N, k_euclidean] int64, indices into the same sample's nodes
  torch::Tensor knn_eigen;      // [B, N, k_eigen] int64 (padded nodes point at node 0)
  int batch_size() const { return static_cast<int>(mask.size(0)); }
};

// All graphs must have the same k's, and all or none carry heights. pad_to (>= every
// num_nodes) fixes N, 0 = the largest. Samples with no valid node get one masked dummy node so
// that N >= 1.
GraphBatch collate(const std::vector<const GraphInput*>& graphs, int pad_to = 0);
GraphBatch collate(const std::vector<GraphInput>& graphs, int pad_to = 0);

// EdgeConv on a static graph: y_i = max_j act(W (x_j - x_i, x_j) + b), j in knn(i).
// polar (3-d input only, EdgeFrame::Polar): the edge feature is first rotated about z into node
// i's radial frame, y_i = max_j act(W (R_i (x_j - x_i), R_i x_j) + b), R_i = rotation by minus
// the azimuth of x_i (identity for a node on the z axis).
class EdgeConvImpl : public torch::nn::Module {
 public:
  EdgeConvImpl(int in_dim, int out_dim, float slope, bool polar = false);
  // x [B, N, C_in], knn [B, N, k] int64 -> [B, N, C_out]. Computed exactly as the Linear on the
  // edge feature, but with the Linear applied per node before the gather:
  // W (x_j - x_i, x_j) + b = (W1 + W2) x_j - W1 x_i + b, where W = [W1 | W2].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& knn);
  // The literal definition (builds [B, N, k, 2 C_in] edge features); for tests.
  torch::Tensor forward_reference(const torch::Tensor& x, const torch::Tensor& knn);

  torch::nn::Linear linear{nullptr};  // weight [C_out, 2 C_in] acting on (x_j - x_i, x_j)
  float slope;
  bool polar;
};
TORCH_MODULE(EdgeConv);

// The polar frame as per-node tensors (no gradient: it depends on the input only). For x
// [B, N, 3] and a layer's weight [C, 6] = [W1 | W2], U = W1 + W2, the pre-activation of edge
// (i, j) is  c_i P_j + s_i Q_j + Z_j - q_i  with (c_i, s_i) = the cosine / sine of x_i's azimuth,
// P = x U_x + y U_y, Q = y U_x - x U_y, Z = z U_z, q_i = W1 R_i x_i - b.
struct PolarTerms {
  torch::Tensor c, s;     // [B, N, 1]
  torch::Tensor P, Q, Z;  // [B, N, C]
  torch::Tensor q;        // [B, N, C]
};
PolarTerms polar_terms(const EdgeConvImpl& layer, const torch::Tensor& x);

// NetVLAD (Arandjelovic et al.) with a node mask: soft assignment softmax(W x + b) over K
// clusters, residuals to the K centres summed over valid nodes, intra-normalised per cluster,
// flattened (cluster-major: [K, D]) and L2-normalised.
class NetVladImpl : public torch::nn::Module {
 public:
  NetVladImpl(int dim, int clusters);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);  // [B,N,D] -> [B,K*D]

  torch::nn::Linear assign{nullptr};  // D -> K
  torch::Tensor centroids;            // [K, D]
};
TORCH_MODULE(NetVlad);

// Layout pooling (NetworkConfig::layout_*): the cell of every node of the batch, [B, N] int64,
// -1 on padded nodes (model::layout_cell on the Euclidean features).
torch::Tensor layout_cells(const GraphBatch& batch, const NetworkConfig& config);
// out[b, m, c] = max over the nodes i of sample b with cells[b, i] == m of h[b, i, c], 0 for a
// cell without nodes; h [B, N, C] float, cells [B, N] int64 (-1 = no cell) -> [B, num_cells * C]
// (cell-major). Differentiable in h: the gradient goes to the arg-max node of each cell (the
// first one on ties).
torch::Tensor layout_pool(const torch::Tensor& h, const torch::Tensor& cells, int num_cells);

// LayoutReadout::Fourier: the pooled grid [B, cells * C] (cell-major, cells sector-major) ->
// [B, (S/2+1) * R * C] magnitudes sqrt(re^2 + im^2 + kFourierEpsilon) of its real DFT along the
// S sectors, frequency-major (kFourierEpsilon: graph.hpp). LayoutReadout::FourierPhase appends
// the relative phase of neighbouring rings, [P, R-1, C] real parts then [P, R-1, C] imaginary
// parts of p / sqrt(sqrt(|p|^2 + kPhaseEpsilon)), p = X_r(f) conj(X_r+1(f)), f = 1 .. P
// (P = config.phase_frequencies()).
torch::Tensor fourier_magnitude(const torch::Tensor& grid, const NetworkConfig& config);

// Every parameter of `module` U(-1/sqrt(fan_in), 1/sqrt(fan_in)) from the library's own generator
// seeded with `seed`, in named_parameters() order (fan_in: a 2-d tensor's second dimension; a
// bias takes its weight's). DscNetImpl::reset_parameters and the PointNetVLAD network use it.
void reset_module_parameters(torch::nn::Module& module, std::uint64_t seed);

class DscNetImpl : public torch::nn::Module {
 public:
  explicit DscNetImpl(const NetworkConfig& config);

  // [B, output_dim] unit-norm descriptors (differentiable).
  torch::Tensor forward(const GraphBatch& batch);
  // Same function with EdgeConv::forward_reference; for tests.
  torch::Tensor forward_reference(const GraphBatch& batch);
  // The first Euclidean layer's input: the centroids [B, N, 3], with the heights appended
  // ([B, N, 4]) when config().has_max_height(); dsc::Error if the batch lacks them (unless it
  // has no valid node at all).
  torch::Tensor euclidean_input(const GraphBatch& batch) const;
  // From the node features [B, N, node_feature_dim] to the descriptors: NetVLAD (+ layout
  // pooling) -> FC -> L2 normalisation. Shared by forward() and train::train_forward().
  torch::Tensor head(const torch::Tensor& nodes, const GraphBatch& batch);

  // Deterministic initialisation from a seed with the library's own generator (independent of
  // torch's global RNG): every Linear weight and bias U(-1/sqrt(fan_in), 1/sqrt(fan_in)),
  // NetVLAD centres U(-1, 1) / sqrt(D), in named_parameters() order.
  void reset_parameters(std::uint64_t seed);

  const NetworkConfig& config() const { return config_; }
  std::int64_t num_parameters() const;

  std::vector<EdgeConv> euclidean_layers;
  std::vector<EdgeConv> eigen_layers;
  NetVlad netvlad{nullptr};
  torch::nn::Linear layout{nullptr};  // node_feature_dim -> layout_width; only with has_layout()
  torch::nn::Linear fc{nullptr};

 private:
  torch::Tensor forward_impl(const GraphBatch& batch, bool reference);
  NetworkConfig config_;
};
TORCH_MODULE(DscNet);

// Model file (format in docs/model.md): magic, format version, JSON (config + parameter names
// and shapes), float32 weights, FNV-1a checksum. save is atomic; load throws dsc::Error on a
// missing, truncated, corrupt, wrong-version or shape-mismatched file.
void save_network(const std::filesystem::path& path, DscNetImpl& net);
DscNet load_network(const std::filesystem::path& path);
// The same as bytes (for tests and caches).
std::string serialize_network(DscNetImpl& net);
DscNet deserialize_network(const std::string& bytes, const std::string& source_name);

// A DscMethod that describes with a snapshot (copy) of the network's current weights; later
// training steps do not change it.
DscMethod make_method(DscNetImpl& net);

}  // namespace dsc::model
