// SGPR: node classes, the semantic graph of hand-made scenes (clusters, sizes, order), the
// network's layers (kNN, EdgeConv, attention pooling, tensor-network head) against values worked
// out by hand, the method's descriptor, symmetry and refusals, the model file, and the golden
// scores of the untrained and the shipped network on a hand-made pair of graphs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <unistd.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/semantic.hpp"
#include "dsc/sgpr.hpp"
#include "test_data.hpp"

using namespace dsc;
using namespace dsc::sgpr;
using Eigen::Vector3f;

namespace {

// Golden scores (DISABLED_PrintConstants prints them): the untrained network of seed 5, and the
// shipped model (recorded with the file of this FNV-1a hash).
constexpr double kSgprGoldenRandom0 = 0.682734787, kSgprGoldenRandom1 = 0.726718783, kSgprGoldenRandom2 = 0.499999523;
constexpr const char* kSgprShippedHash = "df8bade4e4b6b629";
constexpr double kSgprGoldenShipped0 = 0.994845748, kSgprGoldenShipped1 = 0.994693756, kSgprGoldenShipped2 = 0.002248701;

// A lattice of points (step apart) filling the box [lo, lo + size), all of one label.
void add_box(PointCloud& c, Vector3f lo, Vector3f size, float step, std::uint16_t label) {
  for (float x = 0; x < size.x() - 1e-4f; x += step)
    for (float y = 0; y < size.y() - 1e-4f; y += step)
      for (float z = 0; z < size.z() - 1e-4f; z += step) {
        c.points.push_back({lo.x() + x, lo.y() + y, lo.z() + z, 0.f});
        c.labels.push_back(label);
      }
}

Vector3f box_mean(Vector3f lo, Vector3f size, float step) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (float x = 0; x < size.x() - 1e-4f; x += step)
    for (float y = 0; y < size.y() - 1e-4f; y += step)
      for (float z = 0; z < size.z() - 1e-4f; z += step, ++n) sum += Eigen::Vector3d(lo.x() + x, lo.y() + y, lo.z() + z);
  return (sum / n).cast<float>();
}

// A street: road (not a node), two cars, a small car blob (too small), a pole, a facade.
PointCloud street() {
  PointCloud c;
  add_box(c, {-20, -20, -1.8f}, {40, 40, 0.1f}, 0.5f, semantic::kRoad);                   // 6400 road points
  add_box(c, {8, 2, -1.7f}, {1.6f, 0.8f, 0.8f}, 0.2f, semantic::kCar);                    // 8 x 4 x 4 = 128
  add_box(c, {-6, -3, -1.7f}, {1.6f, 0.8f, 0.8f}, 0.2f, semantic::kMovingCar);            // 128, a car too
  add_box(c, {3, 3, -1.7f}, {0.6f, 0.6f, 0.6f}, 0.2f, semantic::kCar);                    // 27: below 100
  add_box(c, {0, 5, -1.7f}, {0.1f, 0.1f, 6.0f}, 0.05f, semantic::kPole);                  // 2 x 2 x 120 = 480
  add_box(c, {-10, 12, -1.7f}, {20, 0.2f, 4}, 0.2f, semantic::kBuilding);                  // 100 x 1 x 20 = 2000
  add_box(c, {15, -15, -1.7f}, {0.4f, 0.4f, 0.4f}, 0.2f, semantic::kPerson);              // not a node class
  return c;
}

std::vector<Node> hand_graph(float shift) {
  return {{0, {8.f + shift, 2.f, -1.3f}, 128},  {0, {-6.f, -3.f + shift, -1.3f}, 128},
          {5, {0.f, 12.f, 0.3f}, 2000},         {7, {-4.f, -9.f, 0.5f}, 900},
          {10, {0.f, 5.f + shift, 1.3f}, 480},  {11, {2.f, 5.f, 1.f}, 60}};
}

}  // namespace

TEST(Sgpr, NodeClassesAreSgprsTwelve) {
  EXPECT_EQ(node_class(semantic::kCar), 0);
  EXPECT_EQ(node_class(semantic::kMovingCar), 0);
  EXPECT_EQ(node_class(semantic::kTruck), 1);
  EXPECT_EQ(node_class(semantic::kBus), 2);  // other-vehicle
  EXPECT_EQ(node_class(semantic::kSidewalk), 3);
  EXPECT_EQ(node_class(semantic::kBuilding), 5);
  EXPECT_EQ(node_class(semantic::kVegetation), 7);
  EXPECT_EQ(node_class(semantic::kTerrain), 9);
  EXPECT_EQ(node_class(semantic::kTrafficSign), 11);
  for (auto raw : {semantic::kRoad, semantic::kParking, semantic::kPerson, semantic::kBicycle, semantic::kUnlabeled,
                   semantic::kOtherStructure})
    EXPECT_EQ(node_class(raw), -1) << raw;
  EXPECT_STREQ(node_class_name(10), "pole");
  EXPECT_STREQ(node_class_name(12), "unknown");
}

TEST(Sgpr, GraphOfAHandMadeStreet) {
  const auto nodes = semantic_graph(street());
  ASSERT_EQ(nodes.size(), 4u);
  // By class, then by range: the car at 6.7 m before the one at 8.2 m; pole; building.
  EXPECT_EQ(nodes[0].cls, 0);
  EXPECT_EQ(nodes[0].points, 128);
  EXPECT_NEAR((nodes[0].centroid - box_mean({-6, -3, -1.7f}, {1.6f, 0.8f, 0.8f}, 0.2f)).norm(), 0.f, 1e-4f);
  EXPECT_EQ(nodes[1].cls, 0);
  EXPECT_NEAR((nodes[1].centroid - box_mean({8, 2, -1.7f}, {1.6f, 0.8f, 0.8f}, 0.2f)).norm(), 0.f, 1e-4f);
  EXPECT_EQ(nodes[2].cls, 5);
  EXPECT_EQ(nodes[2].points, 2000);
  EXPECT_NEAR(nodes[2].centroid.y(), 12.f, 1e-4f);
  EXPECT_EQ(nodes[3].cls, 10);
  EXPECT_EQ(nodes[3].points, 480);
  EXPECT_NEAR((nodes[3].centroid - Vector3f(0.025f, 5.025f, -1.7f + 0.05f * 59.5f)).norm(), 0.f, 1e-3f);
  // The order of the points does not matter.
  PointCloud r = street();
  std::reverse(r.points.begin(), r.points.end());
  std::reverse(r.labels.begin(), r.labels.end());
  const auto again = semantic_graph(r);
  ASSERT_EQ(again.size(), nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    EXPECT_EQ(again[i].cls, nodes[i].cls);
    EXPECT_NEAR((again[i].centroid - nodes[i].centroid).norm(), 0.f, 1e-4f);
  }
}

TEST(Sgpr, ClustersJoinWithinTheClassTolerance) {
  // Two rows of 60 car points (0.1 m apart), a gap between them: 0.3 m joins (tolerance 0.5),
  // 1.0 m does not. As poles (0.2 m) the 0.3 m gap splits them.
  for (const auto& [gap, label, expected] : {std::tuple{0.3f, semantic::kCar, 1u}, std::tuple{1.0f, semantic::kCar, 2u},
                                             std::tuple{0.3f, semantic::kPole, 0u}}) {
    PointCloud c;
    add_box(c, {5, 0, 0}, {6.0f, 0.1f, 0.1f}, 0.1f, label);
    add_box(c, {11.0f - 0.1f + gap, 0, 0}, {6.0f, 0.1f, 0.1f}, 0.1f, label);
    GraphConfig g;
    g.min_points[0] = g.min_points[10] = 60;
    // Poles: two clusters of 60 each would be nodes; with min 61 neither is, joined (120) it would.
    if (label == semantic::kPole) g.min_points[10] = 61;
    EXPECT_EQ(semantic_graph(c, g).size(), expected) << gap << " " << label;
  }
}

TEST(Sgpr, AtMostMaxNodesTheNearestKept) {
  PointCloud c;
  for (int i = 0; i < 5; ++i) add_box(c, {5.f + 10.f * static_cast<float>(i), 0, 0}, {1, 1, 1}, 0.2f, semantic::kCar);  // 125 each
  GraphConfig g;
  g.max_nodes = 3;
  const auto nodes = semantic_graph(c, g);
  ASSERT_EQ(nodes.size(), 3u);
  EXPECT_NEAR(nodes[2].centroid.x(), 25.4f, 1e-4f);
  EXPECT_THROW(node_input(nodes, 2), Error);
  const Eigen::MatrixXf x = node_input(nodes, 4);
  EXPECT_EQ(x.rows(), 4);
  EXPECT_EQ(x.cols(), 15);
  EXPECT_FLOAT_EQ(x(0, 3), 1.f);
  EXPECT_FLOAT_EQ(x.row(0).tail(12).sum(), 1.f);
  EXPECT_FLOAT_EQ(x.row(3).cwiseAbs().sum(), 0.f);  // padding
}

TEST(Sgpr, UnlabelledScansAndBadConfigsAreRefused) {
  PointCloud c;
  c.points.push_back({1, 2, 3, 0});
  EXPECT_THROW(semantic_graph(c), Error);
  EXPECT_TRUE(semantic_graph(PointCloud{}).empty());
  GraphConfig g;
  g.tolerance[3] = 0;
  EXPECT_THROW(semantic_graph(street(), g), Error);
  SgprConfig s;
  s.k = 101;
  EXPECT_THROW(s.validate(), Error);
  const SgprMethod m = SgprMethod::random_init(1);
  try {
    m.describe(c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::BadInput);
    EXPECT_NE(std::string(e.what()).find("label"), std::string::npos);
  }
}

TEST(Sgpr, KnnIncludesItselfTiesToTheLowerIndex) {
  Eigen::MatrixXf x(4, 1);
  x << 0, 1, 3, 1;
  EXPECT_EQ(knn(x, 2), (std::vector<int>{0, 1, 1, 3, 2, 1, 1, 3}));
  EXPECT_EQ(knn(x, 3), (std::vector<int>{0, 1, 3, 1, 3, 0, 2, 1, 3, 1, 3, 0}));
  EXPECT_THROW(knn(x, 5), Error);
}

TEST(Sgpr, EdgeConvByHand) {
  // x = (0, 1, 3), one channel, k = 2; W = [2, -1] on [x_j - x_i; x_i], b = 0.5.
  Eigen::MatrixXf x(3, 1);
  x << 0, 1, 3;
  const auto y = edge_conv(x, {2.f, -1.f}, {0.5f}, 2);
  // Node 0: neighbours 0, 1: max(2*0 - 0, 2*1 - 0) + 0.5 = 2.5. Node 1: neighbours 1, 0:
  // max(0 - 1, -2 - 1) + 0.5 = -0.5 -> LeakyReLU -0.1. Node 2: neighbours 2, 1:
  // max(0 - 3, -4 - 3) + 0.5 = -2.5 -> -0.5.
  EXPECT_FLOAT_EQ(y(0, 0), 2.5f);
  EXPECT_FLOAT_EQ(y(1, 0), -0.1f);
  EXPECT_FLOAT_EQ(y(2, 0), -0.5f);
  EXPECT_THROW(edge_conv(x, {2.f}, {0.5f}, 2), Error);
}

TEST(Sgpr, AttentionPoolingByHand) {
  Eigen::MatrixXf u(2, 2), w = Eigen::MatrixXf::Identity(2, 2);
  u << 1, 0, 0, 2;
  // c = tanh(mean rows) = tanh(0.5, 1); a_1 = sigmoid(tanh 0.5), a_2 = sigmoid(2 tanh 1).
  const float a1 = 1 / (1 + std::exp(-std::tanh(0.5f))), a2 = 1 / (1 + std::exp(-2 * std::tanh(1.f)));
  const Eigen::VectorXf e = attention_pool(u, w);
  EXPECT_NEAR(e[0], a1, 1e-6f);
  EXPECT_NEAR(e[1], 2 * a2, 1e-6f);
}

TEST(Sgpr, TensorNetworkHeadByHand) {
  SgprConfig c;
  c.filters3 = 2;
  c.tensor_neurons = 1;
  c.bottleneck = 1;
  SgprMethod r = SgprMethod::random_init(3, c);
  auto t = r.tensors();
  auto set = [&](const char* name, std::vector<float> v) {
    for (auto& x : t)
      if (x.name == name) x.data = v;
  };
  set("ntn.weight", {1, 2, 0, -1});  // W[a][b]: [[1, 2], [0, -1]]
  set("ntn.block", {0.5f, 0, 0, -0.5f});
  set("ntn.bias", {0.25f});
  set("fc1.weight", {2});
  set("fc1.bias", {-1});
  set("score.weight", {0.5f});
  set("score.bias", {0.1f});
  const SgprMethod m(c, t);
  Eigen::VectorXf e1(2), e2(2);
  e1 << 1, 2;
  e2 << 3, -1;
  // e1^T W e2 = [1, 2] . [3 - 2, 0 + 1] = 1 + 2 = 3; block = 0.5 * 1 - 0.5 * (-1) = 1;
  // s = relu(3 + 1 + 0.25) = 4.25; h = relu(2 * 4.25 - 1) = 7.5; score = sigmoid(3.75 + 0.1).
  EXPECT_NEAR(m.pair_score(e1, e2), 1 / (1 + std::exp(-3.85)), 1e-6);
  // Other order: e2^T W e1 = [3, -1] . [1 + 4, -2] = 17; block = 1.5 - 1 = 0.5; s = 17.75;
  // h = 34.5; z = 17.35.
  EXPECT_NEAR(m.pair_score(e2, e1), 1 / (1 + std::exp(-17.35)), 1e-6);
  // A negative pre-activation is cut by the ReLU: s = 0 -> h = relu(-1) = 0 -> sigmoid(0.1).
  Eigen::VectorXf z(2);
  z << 0, 0;
  set("ntn.bias", {-5});
  EXPECT_NEAR(SgprMethod(c, t).pair_score(z, z), 1 / (1 + std::exp(-0.1)), 1e-6);
}

TEST(SgprMethod, DescriptorSymmetryAndRange) {
  const SgprMethod m = SgprMethod::random_init(11);
  EXPECT_EQ(m.name(), "sgpr");
  EXPECT_FALSE(m.retrieval().key_is_final);
  EXPECT_EQ(m.retrieval().candidates, RetrievalTraits::kAllCandidates);
  const Descriptor a = m.describe(street());
  EXPECT_EQ(a.rows, 100u);
  EXPECT_EQ(a.cols, 4u);
  EXPECT_EQ(a.key.size(), 32u);
  ASSERT_EQ(a.aux.size(), 1u);
  EXPECT_FLOAT_EQ(a.aux[0], 4.f);
  EXPECT_FLOAT_EQ(a.values[0], 0.f);   // the first node: a car
  EXPECT_FLOAT_EQ(a.values[16], -1.f); // row 4: padding
  PointCloud moved = street();
  for (auto& p : moved.points) p.x += 1.5f;
  const Descriptor b = m.describe(moved);
  const double ab = m.similarity(a, b), ba = m.similarity(b, a);
  EXPECT_EQ(ab, ba);
  EXPECT_GE(ab, 0.0);
  EXPECT_LE(ab, 1.0);
  EXPECT_DOUBLE_EQ(m.graph_similarity(semantic_graph(street()), semantic_graph(moved)), ab);
  // Another method's descriptor is refused.
  Descriptor other = a;
  other.key.resize(31);
  EXPECT_THROW(m.similarity(a, other), Error);
  // An empty scan has a descriptor (no nodes): it scores like any other.
  const Descriptor e = m.describe(PointCloud{});
  EXPECT_FLOAT_EQ(e.aux[0], 0.f);
  EXPECT_TRUE(std::isfinite(m.similarity(a, e)));
}

TEST(SgprMethod, ModelFileRoundTripAndDamage) {
  const auto dir = std::filesystem::temp_directory_path() / ("sgpr_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const SgprMethod m = SgprMethod::random_init(4);
  m.save(dir / "m.dscm");
  const SgprMethod back = SgprMethod::load(dir / "m.dscm");
  const auto g1 = hand_graph(0), g2 = hand_graph(0.7f);
  EXPECT_EQ(back.graph_similarity(g1, g2), m.graph_similarity(g1, g2));
  std::string bytes = read_file(dir / "m.dscm");
  for (const auto& [what, damaged] :
       {std::pair<std::string, std::string>{"truncated", bytes.substr(0, bytes.size() / 2)},
        {"flipped", [&] { std::string b = bytes; b[b.size() - 100] ^= 0x40; return b; }()},
        {"magic", [&] { std::string b = bytes; b[0] = 'X'; return b; }()}}) {
    write_file_atomic(dir / "bad.dscm", damaged);
    try {
      SgprMethod::load(dir / "bad.dscm");
      ADD_FAILURE() << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::BadInput) << what;
      EXPECT_NE(std::string(e.what()).find("bad.dscm"), std::string::npos) << what << ": " << e.what();
    }
  }
  EXPECT_THROW(SgprMethod::load(dir / "missing.dscm"), Error);
  std::filesystem::remove_all(dir);
}

namespace {

// Scores of the hand-made pairs: the graph with itself, moved by 0.7 m, and against a reversed
// street (other classes, other places).
std::array<double, 3> golden_of(const SgprMethod& m) {
  std::vector<Node> far = hand_graph(0);
  for (auto& n : far) n.centroid = -n.centroid + Vector3f(30, 0, 0), n.cls = (n.cls + 5) % kNodeClasses;
  return {m.graph_similarity(hand_graph(0), hand_graph(0)), m.graph_similarity(hand_graph(0), hand_graph(0.7f)),
          m.graph_similarity(hand_graph(0), far)};
}

}  // namespace

TEST(SgprGolden, UntrainedNetworkOnHandMadeGraphs) {
  const auto g = golden_of(SgprMethod::random_init(5));
  const std::array<double, 3> expected{kSgprGoldenRandom0, kSgprGoldenRandom1, kSgprGoldenRandom2};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[i], expected[i], 1e-5) << i;
}

TEST(SgprGolden, ShippedModelOnHandMadeGraphs) {
  const auto path = test::source_dir() / "models" / "sgpr.dscm";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "models/sgpr.dscm not shipped";
  const std::string hash = hex16(fnv1a(read_file(path)));
  if (hash != kSgprShippedHash)
    GTEST_SKIP() << "models/sgpr.dscm (FNV-1a " << hash << ") is not the model the golden scores were recorded with";
  const auto g = golden_of(SgprMethod::load(path));
  const std::array<double, 3> expected{kSgprGoldenShipped0, kSgprGoldenShipped1, kSgprGoldenShipped2};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g[i], expected[i], 1e-5) << i;
  // Trained: the graph with itself and moved by 0.7 m scores above the other street.
  EXPECT_GT(g[0], g[2]);
  EXPECT_GT(g[1], g[2]);
}

TEST(SgprGolden, DISABLED_PrintConstants) {
  const auto r = golden_of(SgprMethod::random_init(5));
  std::printf("random %.9f %.9f %.9f\n", r[0], r[1], r[2]);
  const auto path = test::source_dir() / "models" / "sgpr.dscm";
  if (std::filesystem::exists(path)) {
    const auto s = golden_of(SgprMethod::load(path));
    std::printf("shipped %s %.9f %.9f %.9f\n", hex16(fnv1a(read_file(path))).c_str(), s[0], s[1], s[2]);
  }
}
