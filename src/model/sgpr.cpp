// SGPR: the semantic graph of a labelled scan and the graph similarity network's plain forward
// (Eigen; no LibTorch needed for inference). Written from the paper and the behaviour of its
// public code (kxhit/SG_PR): node classes, per-class clustering, the layer sizes; see
// docs/baselines.md for where and why this differs.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <tuple>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/locus.hpp"
#include "dsc/resources.hpp"
#include "dsc/semantic.hpp"
#include "dsc/sgpr.hpp"
#include "dsc/splitmix64.hpp"
#include "tensor_file.hpp"

namespace dsc::sgpr {

namespace {

constexpr model::TensorFileFormat kFormat{{'D', 'S', 'C', 'S', 'G', 'P', 'R', '1'}, SgprConfig::kFormatVersion,
                                          "SGPR model file"};

// SemanticKITTI evaluation class -> node class (SGPR's node_map), -1: not a node.
constexpr int kNodeOfTrainClass[semantic::kTrainClasses] = {-1, 0, -1, -1, 1, 2, -1, -1, -1, -1,
                                                            -1, 3, 4,  5,  6, 7, 8,  9,  10, 11};
constexpr const char* kNodeNames[kNodeClasses] = {"car",   "truck",      "other-vehicle", "sidewalk",
                                                  "other-ground", "building", "fence", "vegetation",
                                                  "trunk", "terrain",    "pole",          "traffic-sign"};

std::int64_t cell_of(float v, double size) { return static_cast<std::int64_t>(std::floor(v / size)); }

float leaky(float v) { return v > 0.f ? v : 0.2f * v; }
float sigmoid(float v) { return 1.f / (1.f + std::exp(-v)); }

// Row-major rows x cols weights as an Eigen matrix.
Eigen::MatrixXf matrix(const SgprTensor& t) {
  const auto rows = static_cast<Eigen::Index>(t.shape[0]);
  const auto cols = static_cast<Eigen::Index>(t.data.size()) / rows;
  return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(t.data.data(), rows, cols);
}

nlohmann::json to_json(const SgprConfig& c) {
  const auto& g = c.graph;
  return {{"tolerance", g.tolerance}, {"min_points", g.min_points}, {"max_range", g.max_range}, {"max_points", g.max_points},
          {"voxel_fraction", g.voxel_fraction}, {"max_nodes", g.max_nodes}, {"k", c.k},
          {"filters1", c.filters1}, {"filters2", c.filters2}, {"filters3", c.filters3},
          {"tensor_neurons", c.tensor_neurons}, {"bottleneck", c.bottleneck}};
}

SgprConfig from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("sgpr config: not a JSON object");
  const auto num = [](const nlohmann::json& v, const std::string& key) {
    if (!v.is_number()) throw Error("sgpr config: " + key + " is not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::abs(d) > 1e6) throw Error("sgpr config: " + key + " out of range");
    return d;
  };
  const auto integer = [](const nlohmann::json& v, const std::string& key) {
    if (!v.is_number_integer() || std::llabs(v.get<std::int64_t>()) > 1000000)
      throw Error("sgpr config: " + key + " is not an integer in range");
    return v.get<int>();
  };
  SgprConfig c;
  auto& g = c.graph;
  const auto& tol = j.at("tolerance");
  const auto& mp = j.at("min_points");
  if (!tol.is_array() || tol.size() != kNodeClasses || !mp.is_array() || mp.size() != kNodeClasses)
    throw Error("sgpr config: tolerance and min_points need one value per node class (12)");
  for (int i = 0; i < kNodeClasses; ++i) {
    g.tolerance[i] = num(tol[i], "tolerance");
    g.min_points[i] = integer(mp[i], "min_points");
  }
  g.max_range = num(j.at("max_range"), "max_range");
  g.max_points = integer(j.at("max_points"), "max_points");
  g.voxel_fraction = num(j.at("voxel_fraction"), "voxel_fraction");
  g.max_nodes = integer(j.at("max_nodes"), "max_nodes");
  c.k = integer(j.at("k"), "k");
  c.filters1 = integer(j.at("filters1"), "filters1");
  c.filters2 = integer(j.at("filters2"), "filters2");
  c.filters3 = integer(j.at("filters3"), "filters3");
  c.tensor_neurons = integer(j.at("tensor_neurons"), "tensor_neurons");
  c.bottleneck = integer(j.at("bottleneck"), "bottleneck");
  c.validate();
  return c;
}

}  // namespace

int node_class(std::uint16_t raw_label) noexcept { return kNodeOfTrainClass[semantic::train_class(raw_label)]; }

const char* node_class_name(int c) noexcept { return c >= 0 && c < kNodeClasses ? kNodeNames[c] : "unknown"; }

void GraphConfig::validate() const {
  for (int i = 0; i < kNodeClasses; ++i)
    if (!(tolerance[i] > 0) || tolerance[i] > 100 || min_points[i] < 1)
      throw Error(std::string("sgpr graph config: the tolerance of ") + kNodeNames[i] +
                  " must be in (0, 100] m and its min_points >= 1");
  if (!(max_range > 0) || max_range > 10000) throw Error("sgpr graph config: max_range must be in (0, 10000] m");
  if (max_points < 1) throw Error("sgpr graph config: max_points must be >= 1");
  if (!(voxel_fraction > 0) || voxel_fraction > 1) throw Error("sgpr graph config: voxel_fraction must be in (0, 1]");
  if (max_nodes < 1 || max_nodes > 10000) throw Error("sgpr graph config: max_nodes must be in [1, 10000]");
}

void SgprConfig::validate() const {
  graph.validate();
  const auto bad = [](int v, int lo, int hi) { return v < lo || v > hi; };
  if (bad(k, 1, graph.max_nodes)) throw Error("sgpr config: k must be in [1, max_nodes]");
  if (bad(filters1, 1, 1024) || bad(filters2, 1, 1024) || bad(filters3, 1, 1024) || bad(tensor_neurons, 1, 256) ||
      bad(bottleneck, 1, 256))
    throw Error("sgpr config: filters1..3 in [1, 1024], tensor_neurons and bottleneck in [1, 256]");
}

std::vector<Node> semantic_graph(const PointCloud& cloud, const GraphConfig& config) {
  config.validate();
  if (!cloud.empty() && !cloud.labelled())
    throw Error("sgpr needs a SemanticKITTI label per point (labels/NNNNNN.label next to velodyne/, or simulated "
                "scans); this scan has " + std::to_string(cloud.size()) + " points and " +
                std::to_string(cloud.labels.size()) + " labels");
  using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
  // Per class: voxels in key order (the graph does not depend on the order of the points).
  std::array<std::map<Key, std::pair<Eigen::Vector3d, int>>, kNodeClasses> voxels;
  const double r2 = config.max_range * config.max_range;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point& p = cloud.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    if (static_cast<double>(p.x) * p.x + static_cast<double>(p.y) * p.y + static_cast<double>(p.z) * p.z > r2) continue;
    const int c = node_class(cloud.labels[i]);
    if (c < 0) continue;
    const double v = config.tolerance[c] * config.voxel_fraction;
    auto& cell = voxels[c][Key{cell_of(p.x, v), cell_of(p.y, v), cell_of(p.z, v)}];
    if (cell.second == 0) cell.first.setZero();
    cell.first += Eigen::Vector3d(p.x, p.y, p.z);
    ++cell.second;
  }
  std::vector<Node> nodes;
  for (int c = 0; c < kNodeClasses; ++c) {
    std::vector<Eigen::Vector3f> centres;
    std::vector<const std::pair<Eigen::Vector3d, int>*> cells;
    for (const auto& [key, cell] : voxels[c]) {
      centres.push_back((cell.first / cell.second).cast<float>());
      cells.push_back(&cell);
    }
    if (centres.empty()) continue;
    const auto label = locus::euclidean_clusters(centres, config.tolerance[c]);
    const int clusters = *std::max_element(label.begin(), label.end()) + 1;
    std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(clusters), Eigen::Vector3d::Zero());
    std::vector<int> count(static_cast<std::size_t>(clusters), 0);
    for (std::size_t i = 0; i < centres.size(); ++i) {
      sum[label[i]] += cells[i]->first;
      count[label[i]] += cells[i]->second;
    }
    for (int k = 0; k < clusters; ++k)
      if (count[k] >= config.min_points[c] && count[k] <= config.max_points)
        nodes.push_back({c, (sum[k] / count[k]).cast<float>(), count[k]});
  }
  const auto nearer = [](const Node& a, const Node& b) {
    const float ra = a.centroid.norm(), rb = b.centroid.norm();
    return std::make_tuple(ra, a.centroid.x(), a.centroid.y(), a.centroid.z()) <
           std::make_tuple(rb, b.centroid.x(), b.centroid.y(), b.centroid.z());
  };
  if (static_cast<int>(nodes.size()) > config.max_nodes) {
    std::stable_sort(nodes.begin(), nodes.end(), nearer);
    nodes.resize(static_cast<std::size_t>(config.max_nodes));
  }
  std::stable_sort(nodes.begin(), nodes.end(), [&](const Node& a, const Node& b) {
    return a.cls != b.cls ? a.cls < b.cls : nearer(a, b);
  });
  return nodes;
}

Eigen::MatrixXf node_input(const std::vector<Node>& nodes, int max_nodes) {
  if (static_cast<int>(nodes.size()) > max_nodes)
    throw Error("sgpr: " + std::to_string(nodes.size()) + " nodes, more than the network's " + std::to_string(max_nodes));
  Eigen::MatrixXf x = Eigen::MatrixXf::Zero(max_nodes, 3 + kNodeClasses);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    if (n.cls < 0 || n.cls >= kNodeClasses) throw Error("sgpr: a node of class " + std::to_string(n.cls) + " (0..11)");
    const auto r = static_cast<Eigen::Index>(i);
    x.block<1, 3>(r, 0) = n.centroid.transpose();
    x(r, 3 + n.cls) = 1.f;
  }
  return x;
}

std::vector<int> knn(const Eigen::MatrixXf& x, int k) {
  const auto n = static_cast<int>(x.rows());
  if (k < 1 || k > n) throw Error("sgpr::knn: k = " + std::to_string(k) + " for " + std::to_string(n) + " rows");
  std::vector<int> out(static_cast<std::size_t>(n) * k);
  std::vector<std::pair<float, int>> d(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) d[j] = {(x.row(j) - x.row(i)).squaredNorm(), j};
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (int m = 0; m < k; ++m) out[static_cast<std::size_t>(i) * k + m] = d[m].second;
  }
  return out;
}

Eigen::MatrixXf edge_conv(const Eigen::MatrixXf& x, const std::vector<float>& w, const std::vector<float>& b, int k) {
  const auto n = x.rows(), c = x.cols();
  const auto out = static_cast<Eigen::Index>(b.size());
  if (static_cast<Eigen::Index>(w.size()) != out * 2 * c)
    throw Error("sgpr::edge_conv: weights of " + std::to_string(w.size()) + " values for " + std::to_string(out) +
                " x " + std::to_string(2 * c));
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> W(w.data(), out, 2 * c);
  // W [x_j - x_i; x_i] = W1 x_j + (W2 - W1) x_i; LeakyReLU is increasing, so the max over j
  // moves inside: out_i = LeakyReLU(max_j W1 x_j + (W2 - W1) x_i + b).
  const Eigen::MatrixXf p = x * W.leftCols(c).transpose();
  Eigen::MatrixXf q = x * (W.rightCols(c) - W.leftCols(c)).transpose();
  const auto idx = knn(x, k);
  Eigen::MatrixXf y(n, out);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index o = 0; o < out; ++o) {
      float m = -std::numeric_limits<float>::infinity();
      for (int j = 0; j < k; ++j) m = std::max(m, p(idx[static_cast<std::size_t>(i) * k + j], o));
      y(i, o) = leaky(m + q(i, o) + b[static_cast<std::size_t>(o)]);
    }
  return y;
}

Eigen::VectorXf attention_pool(const Eigen::MatrixXf& u, const Eigen::MatrixXf& w) {
  if (u.cols() != w.rows() || w.rows() != w.cols() || u.rows() == 0)
    throw Error("sgpr::attention_pool: embeddings and weights of other sizes");
  const Eigen::VectorXf context = ((u * w).colwise().mean()).transpose().array().tanh();
  const Eigen::VectorXf a = (u * context).unaryExpr([](float v) { return sigmoid(v); });
  return u.transpose() * a;
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> sgpr_tensor_shapes(const SgprConfig& c) {
  const std::int64_t f1 = c.filters1, f2 = c.filters2, f3 = c.filters3, t = c.tensor_neurons, bn = c.bottleneck;
  return {{"geo1.weight", {f1, 6}},          {"geo1.bias", {f1}},
          {"geo2.weight", {f2, 2 * f1}},     {"geo2.bias", {f2}},
          {"geo3.weight", {f3, 2 * f2}},     {"geo3.bias", {f3}},
          {"sem1.weight", {f1, 2 * kNodeClasses}}, {"sem1.bias", {f1}},
          {"sem2.weight", {f2, 2 * f1}},     {"sem2.bias", {f2}},
          {"sem3.weight", {f3, 2 * f2}},     {"sem3.bias", {f3}},
          {"end.weight", {f3, 2 * f3}},      {"end.bias", {f3}},
          {"att.weight", {f3, f3}},          {"ntn.weight", {f3, f3, t}},
          {"ntn.block", {t, 2 * f3}},        {"ntn.bias", {t}},
          {"fc1.weight", {bn, t}},           {"fc1.bias", {bn}},
          {"score.weight", {1, bn}},         {"score.bias", {1}}};
}

SgprMethod::SgprMethod(SgprConfig config, std::vector<SgprTensor> tensors)
    : config_(std::move(config)), tensors_(std::move(tensors)) {
  config_.validate();
  model::check_tensors("sgpr model", sgpr_tensor_shapes(config_), tensors_);
}

SgprMethod SgprMethod::random_init(std::uint64_t seed, const SgprConfig& config) {
  config.validate();
  SplitMix64 rng(seed);
  std::vector<SgprTensor> t;
  for (const auto& [name, shape] : sgpr_tensor_shapes(config)) {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    SgprTensor x{name, shape, std::vector<float>(static_cast<std::size_t>(n), 0.f)};
    if (shape.size() > 1) {  // Xavier-uniform
      const std::int64_t rest = n / (shape[0] * shape[1]);
      const double bound = std::sqrt(6.0 / static_cast<double>((shape[0] + shape[1]) * rest));
      for (auto& v : x.data) v = static_cast<float>((2 * rng.uniform() - 1) * bound);
    }
    t.push_back(std::move(x));
  }
  return SgprMethod(config, std::move(t));
}

SgprMethod SgprMethod::load(const std::filesystem::path& path) {
  return model::load_tensor_model<SgprMethod, SgprTensor>(path, kFormat, from_json);
}

void SgprMethod::save(const std::filesystem::path& path) const {
  model::save_tensor_model(path, kFormat, to_json(config_), tensors_);
}

std::filesystem::path SgprMethod::default_model_path() {
  if (const char* env = std::getenv("DSC_SGPR_MODEL"); env && *env) return env;
  return model_path("sgpr.dscm");
}

Eigen::VectorXf SgprMethod::embed(const std::vector<Node>& nodes) const {
  const SgprConfig& c = config_;
  const Eigen::MatrixXf x = node_input(nodes, c.graph.max_nodes);
  const auto conv = [&](const Eigen::MatrixXf& in, std::size_t t) {
    return edge_conv(in, tensor(t).data, tensor(t + 1).data, c.k);
  };
  const Eigen::MatrixXf geo = conv(conv(conv(x.leftCols(3), 0), 2), 4);
  const Eigen::MatrixXf sem = conv(conv(conv(x.rightCols(kNodeClasses), 6), 8), 10);
  Eigen::MatrixXf cat(x.rows(), geo.cols() + sem.cols());
  cat << geo, sem;
  Eigen::MatrixXf u = cat * matrix(tensor(12)).transpose();
  const auto& b = tensor(13).data;
  for (Eigen::Index i = 0; i < u.rows(); ++i)
    for (Eigen::Index o = 0; o < u.cols(); ++o) u(i, o) = leaky(u(i, o) + b[static_cast<std::size_t>(o)]);
  return attention_pool(u, matrix(tensor(14)));
}

double SgprMethod::pair_score(const Eigen::VectorXf& e1, const Eigen::VectorXf& e2) const {
  const int f = config_.filters3, t = config_.tensor_neurons;
  if (e1.size() != f || e2.size() != f) throw Error("sgpr: embeddings of " + std::to_string(f) + " values needed");
  const auto& w = tensor(15).data;  // [a][b][t]
  Eigen::VectorXf s = matrix(tensor(16)).leftCols(f) * e1 + matrix(tensor(16)).rightCols(f) * e2;
  for (int k = 0; k < t; ++k) {
    float bil = 0.f;
    for (int a = 0; a < f; ++a) {
      float row = 0.f;
      for (int bb = 0; bb < f; ++bb) row += w[(static_cast<std::size_t>(a) * f + bb) * t + k] * e2[bb];
      bil += e1[a] * row;
    }
    s[k] = std::max(0.f, s[k] + bil + tensor(17).data[static_cast<std::size_t>(k)]);
  }
  Eigen::VectorXf h = matrix(tensor(18)) * s;
  for (Eigen::Index i = 0; i < h.size(); ++i) h[i] = std::max(0.f, h[i] + tensor(19).data[static_cast<std::size_t>(i)]);
  const float z = (matrix(tensor(20)) * h)(0) + tensor(21).data[0];
  return sigmoid(z);
}

double SgprMethod::graph_similarity(const std::vector<Node>& a, const std::vector<Node>& b) const {
  const Eigen::VectorXf ea = embed(a), eb = embed(b);
  return 0.5 * (pair_score(ea, eb) + pair_score(eb, ea));
}

Descriptor SgprMethod::describe(const PointCloud& cloud) const {
  const auto nodes = semantic_graph(cloud, config_.graph);
  const int m = config_.graph.max_nodes;
  Descriptor d;
  d.rows = static_cast<std::uint32_t>(m);
  d.cols = 4;
  d.values.assign(static_cast<std::size_t>(m) * 4, 0.f);
  for (int i = 0; i < m; ++i) d.values[static_cast<std::size_t>(i) * 4] = -1.f;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    float* row = d.values.data() + 4 * i;
    row[0] = static_cast<float>(nodes[i].cls);
    row[1] = nodes[i].centroid.x();
    row[2] = nodes[i].centroid.y();
    row[3] = nodes[i].centroid.z();
  }
  const Eigen::VectorXf e = embed(nodes);
  d.key.assign(e.data(), e.data() + e.size());
  d.aux = {static_cast<float>(nodes.size())};
  return d;
}

double SgprMethod::similarity(const Descriptor& a, const Descriptor& b) const {
  const auto f = static_cast<std::size_t>(config_.filters3);
  const auto vals = static_cast<std::size_t>(config_.graph.max_nodes) * 4;
  for (const Descriptor* d : {&a, &b})
    if (d->key.size() != f || (!d->values.empty() && d->values.size() != vals))
      throw Error("sgpr: a descriptor of another shape (key " + std::to_string(d->key.size()) + ", values " +
                  std::to_string(d->values.size()) + "; expected key " + std::to_string(f) + ", values " +
                  std::to_string(vals) + ")");
  const Eigen::Map<const Eigen::VectorXf> ea(a.key.data(), static_cast<Eigen::Index>(f));
  const Eigen::Map<const Eigen::VectorXf> eb(b.key.data(), static_cast<Eigen::Index>(f));
  return 0.5 * (pair_score(ea, eb) + pair_score(eb, ea));
}

}  // namespace dsc::sgpr
