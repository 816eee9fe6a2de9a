// Tests of the DSC network: descriptor properties, invariances, the fast inference path against
// the torch training path, model file round trips and failures, golden values.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include <limits>

#include "dsc/atomic_file.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "fast_net.hpp"
#include "graph.hpp"
#include "method_impl.hpp"
#include "network.hpp"
#include "test_clouds.hpp"
#include "test_data.hpp"

namespace {

using dsc::DscMethod;
using dsc::NetworkConfig;
using dsc::PointCloud;
namespace model = dsc::model;

// Uniform [0, 1) from mt19937_64 with a fixed conversion (portable, unlike std distributions).
struct Rng {
  std::mt19937_64 g;
  explicit Rng(std::uint64_t seed) : g(seed) {}
  float u() { return static_cast<float>(g() >> 40) * (1.0f / 16777216.0f); }
  float u(float a, float b) { return a + (b - a) * u(); }
};

// A hand-made scene: noisy ground, boxes (buildings, cars) and poles around the sensor.
PointCloud synthetic_scene(std::uint64_t seed) {
  Rng r(seed);
  PointCloud c;
  auto add = [&](float x, float y, float z) { c.points.push_back({x, y, z, 0.5f}); };
  for (int i = 0; i < 6000; ++i) {
    const float rho = r.u(2.f, 59.f), th = r.u(0.f, 6.2831853f);
    add(rho * std::cos(th), rho * std::sin(th), -1.7f + r.u(-0.03f, 0.03f));
  }
  for (int b = 0; b < 14; ++b) {
    const float rho = r.u(6.f, 50.f), th = r.u(0.f, 6.2831853f);
    const float cx = rho * std::cos(th), cy = rho * std::sin(th);
    const float sx = r.u(1.f, 6.f), sy = r.u(1.f, 6.f), h = r.u(1.f, 6.f);
    for (int i = 0; i < 400; ++i) {
      // A point on one of the four walls.
      const int wall = static_cast<int>(r.u() * 4.f) % 4;
      const float t = r.u(-0.5f, 0.5f), z = r.u(-1.7f, -1.7f + h);
      const float x = wall < 2 ? cx + t * sx : cx + (wall == 2 ? -0.5f : 0.5f) * sx;
      const float y = wall < 2 ? cy + (wall == 0 ? -0.5f : 0.5f) * sy : cy + t * sy;
      add(x, y, z);
    }
  }
  for (int p = 0; p < 10; ++p) {
    const float rho = r.u(4.f, 40.f), th = r.u(0.f, 6.2831853f);
    for (int i = 0; i < 120; ++i) {
      const float a = r.u(0.f, 6.2831853f);
      add(rho * std::cos(th) + 0.15f * std::cos(a), rho * std::sin(th) + 0.15f * std::sin(a), r.u(-1.7f, 3.f));
    }
  }
  return c;
}

float norm(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += static_cast<double>(x) * x;
  return static_cast<float>(std::sqrt(s));
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  float worst = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

void expect_near(const std::vector<float>& a, const std::vector<float>& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_LE(max_abs_diff(a, b), tol);
}

std::vector<float> row(const torch::Tensor& t, std::int64_t r) {
  auto x = t[r].contiguous();
  return {x.data_ptr<float>(), x.data_ptr<float>() + x.numel()};
}

model::NamedWeights weights_of(model::DscNetImpl& net) {
  model::NamedWeights w;
  for (const auto& p : net.named_parameters()) {
    auto v = p.value().detach().contiguous();
    w[p.key()] = {v.data_ptr<float>(), v.data_ptr<float>() + v.numel()};
  }
  return w;
}

// The graph with its nodes in the order perm (new node i is old node perm[i]).
model::GraphInput permute(const model::GraphInput& g, const std::vector<int>& perm) {
  model::GraphInput p = g;
  std::vector<int> inv(perm.size());
  for (std::size_t i = 0; i < perm.size(); ++i) inv[static_cast<std::size_t>(perm[i])] = static_cast<int>(i);
  for (std::size_t i = 0; i < perm.size(); ++i) {
    const std::size_t o = static_cast<std::size_t>(perm[i]);
    p.segment[i] = g.segment[o];
    for (int d = 0; d < 3; ++d) {
      p.euclidean[3 * i + d] = g.euclidean[3 * o + d];
      p.eigen[3 * i + d] = g.eigen[3 * o + d];
    }
    if (!g.height.empty()) p.height[i] = g.height[o];
    for (int j = 0; j < g.k_euclidean; ++j)
      p.knn_euclidean[i * g.k_euclidean + j] = inv[static_cast<std::size_t>(g.knn_euclidean[o * g.k_euclidean + j])];
    for (int j = 0; j < g.k_eigen; ++j)
      p.knn_eigen[i * g.k_eigen + j] = inv[static_cast<std::size_t>(g.knn_eigen[o * g.k_eigen + j])];
  }
  return p;
}

// Every ModelTest runs for the paper's sensor frame, for the yaw-invariant polar frame, for
// the sensor frame with layout pooling (8 x 6 cells), and for that with the segment height input.
// The last variant is the one-pass yaw-invariant network: polar frame, height, layout pooling
// read out as Fourier magnitudes along the sectors; the one after it adds the rings' relative
// phase (FourierPhase).
struct Variant {
  dsc::EdgeFrame frame;
  bool layout;
  bool height = false;
  bool fourier = false;
  bool phase = false;
};
class ModelTest : public ::testing::TestWithParam<Variant> {
 protected:
  void SetUp() override {
    dsc::set_num_threads(1);
    config.euclidean_frame = GetParam().frame;
    if (GetParam().layout) {
      config.layout_sectors = 8;
      config.layout_rings = 6;
      config.layout_width = 8;
    }
    if (GetParam().height) config.max_height_unit = 2.f;
    if (GetParam().fourier) config.layout_readout = dsc::LayoutReadout::Fourier;
    if (GetParam().phase) config.layout_readout = dsc::LayoutReadout::FourierPhase;
    net = model::DscNet(config);
    net->reset_parameters(42);
    fast = std::make_unique<model::FastNet>(config, weights_of(*net));
    features = dsc::compute_segment_features(synthetic_scene(7), config.features);
    graph = model::build_graph(features, config);
  }
  NetworkConfig config;
  model::DscNet net{nullptr};
  std::unique_ptr<model::FastNet> fast;
  dsc::SegmentFeatures features;
  model::GraphInput graph;
};

TEST(Graph, KnnOnALineIsExactWithSelfFirstAndPadding) {
  // Points at x = 0, 1, 3, 7.
  const std::vector<float> pts = {0, 0, 0, 1, 0, 0, 3, 0, 0, 7, 0, 0};
  EXPECT_EQ(model::knn_graph(pts, 4, 2), (std::vector<std::int32_t>{0, 1, 1, 0, 2, 1, 3, 2}));
  EXPECT_EQ(model::knn_graph(pts, 4, 3), (std::vector<std::int32_t>{0, 1, 2, 1, 0, 2, 2, 1, 0, 3, 2, 1}));
  // Fewer nodes than k: the last neighbour repeats.
  const std::vector<float> two = {0, 0, 0, 2, 0, 0};
  EXPECT_EQ(model::knn_graph(two, 2, 4), (std::vector<std::int32_t>{0, 1, 1, 1, 1, 0, 0, 0}));
  EXPECT_TRUE(model::knn_graph({}, 0, 4).empty());
}

// Distances of each row's neighbours, against the k smallest by brute force (self first).
void expect_exact_knn(const std::vector<float>& pts, int n, int k, const std::vector<std::int32_t>& knn) {
  auto d2 = [&](int i, int j) {
    double s = 0;
    for (int d = 0; d < 3; ++d) s += std::pow(static_cast<double>(pts[3 * i + d]) - pts[3 * j + d], 2);
    return s;
  };
  int bad = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<double> all;
    for (int j = 0; j < n; ++j)
      if (j != i) all.push_back(d2(i, j));
    std::sort(all.begin(), all.end());
    const std::int32_t* row = &knn[static_cast<std::size_t>(i) * k];
    if (row[0] != i) ++bad;
    const int others = std::min(k - 1, n - 1);
    for (int j = 1; j <= others; ++j)
      if (std::abs(d2(i, row[j]) - all[static_cast<std::size_t>(j - 1)]) > 1e-9 || row[j] == i) ++bad;
  }
  EXPECT_EQ(bad, 0);
}

TEST(Graph, KnnIsExactOnVariedClouds) {
  Rng r(5);
  for (int kind = 0; kind < 6; ++kind) {
    const int n = kind == 5 ? 7 : 400 + 50 * kind;
    std::vector<float> p(3 * static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      float* q = &p[3 * static_cast<std::size_t>(i)];
      switch (kind) {
        case 0: q[0] = r.u(-1, 1), q[1] = r.u(-1, 1), q[2] = r.u(-1, 1); break;           // uniform cube
        case 1: q[0] = r.u(-1, 1), q[1] = r.u(-1, 1), q[2] = 0.05f; break;                // flat
        case 2: {                                                                          // clusters + outliers
          const float c = static_cast<float>(i % 4);
          q[0] = 3.f * c + 0.01f * r.u(), q[1] = -2.f * c + 0.01f * r.u(), q[2] = (i % 50 == 0) ? 40.f * r.u() : 0.01f * r.u();
          break;
        }
        case 3: { const float rho = 1.f / (0.02f + r.u()), th = r.u(0, 6.28f);            // dense centre, sparse rim
          q[0] = rho * std::cos(th), q[1] = rho * std::sin(th), q[2] = r.u(-0.1f, 0.1f); break; }
        case 4: q[0] = std::floor(r.u(0, 5)), q[1] = std::floor(r.u(0, 5)), q[2] = 0.f; break;  // many duplicates
        default: q[0] = r.u(), q[1] = r.u(), q[2] = r.u(); break;                           // fewer than k
      }
    }
    for (int k : {1, 5, 12, 16}) {
      const auto g = model::knn_graph(p, n, k);
      expect_exact_knn(p, n, k, g);
    }
  }
  EXPECT_THROW(model::knn_graph({0.f, NAN, 0.f}, 1, 3), dsc::Error);
}

TEST(Graph, EigenTransforms) {
  const float l[3] = {4.f, 1.f, 0.f};
  float o[3];
  model::transform_eigenvalues(l, dsc::EigenTransform::Raw, 1e-4f, o);
  EXPECT_EQ(o[0], 4.f);
  EXPECT_EQ(o[2], 0.f);
  model::transform_eigenvalues(l, dsc::EigenTransform::Log, 1e-4f, o);
  EXPECT_FLOAT_EQ(o[0], std::log(4.0001f));
  EXPECT_FLOAT_EQ(o[2], std::log(1e-4f));
  model::transform_eigenvalues(l, dsc::EigenTransform::Ratios, 1e-4f, o);
  EXPECT_FLOAT_EQ(o[0], 0.75f);
  EXPECT_FLOAT_EQ(o[1], 0.25f);
  EXPECT_FLOAT_EQ(o[2], 0.f);
  const float z[3] = {0.f, 0.f, 0.f};
  model::transform_eigenvalues(z, dsc::EigenTransform::Ratios, 1e-4f, o);
  EXPECT_EQ(o[0], 0.f);
}

TEST(Graph, NodesAreTheValidSegmentsWithNormalisedFeatures) {
  NetworkConfig c;
  dsc::SegmentFeatures f =
      dsc::SegmentFeatures::empty(c.features.segmentation.num_sectors, c.features.segmentation.num_rings);
  for (std::size_t s : {5u, 77u, 400u}) {
    f.mask[s] = 1;
    f.counts[s] = 10;
    f.centroids[3 * s] = 30.f;
    f.eigenvalues[3 * s] = 1.f;
  }
  f.centroids[3 * 6] = 99.f;  // an invalid segment's values are ignored
  const auto g = model::build_graph(f, c);
  EXPECT_EQ(g.num_nodes, 3);
  EXPECT_EQ(g.segment, (std::vector<std::int32_t>{5, 77, 400}));
  EXPECT_FLOAT_EQ(g.euclidean[0], 0.5f);  // 30 m / 60 m
  EXPECT_FLOAT_EQ(g.eigen[0], std::log(1.0001f));
  EXPECT_EQ(g.knn_euclidean.size(), 3u * static_cast<std::size_t>(c.k_euclidean));
  dsc::SegmentFeatures wrong = f;
  wrong.num_rings = 10;
  EXPECT_THROW(model::build_graph(wrong, c), dsc::Error);
}

TEST(Config, JsonRoundTripAndValidation) {
  NetworkConfig c;
  c.k_eigen = 7;
  c.eigen_widths = {16, 24, 40};
  c.eigen_transform = dsc::EigenTransform::Ratios;
  c.features.min_points = 9;
  const auto back = model::config_from_json(model::config_to_json(c));
  EXPECT_EQ(back.k_eigen, 7);
  EXPECT_EQ(back.eigen_widths, c.eigen_widths);
  EXPECT_EQ(back.eigen_transform, dsc::EigenTransform::Ratios);
  EXPECT_EQ(back.features.min_points, 9);
  EXPECT_EQ(model::config_to_json(back), model::config_to_json(c));
  EXPECT_THROW(model::config_from_json("{\"k_euclidean\": 0}"), dsc::Error);
  EXPECT_THROW(model::config_from_json("{\"eigen_transform\": \"cubic\"}"), dsc::Error);
  EXPECT_THROW(model::config_from_json("{\"euclidean_frame\": \"cylindrical\"}"), dsc::Error);
  // A file written before the option existed is the paper's sensor frame.
  EXPECT_EQ(model::config_from_json("{}").euclidean_frame, dsc::EdgeFrame::Sensor);
  NetworkConfig p;
  p.euclidean_frame = dsc::EdgeFrame::Polar;
  EXPECT_EQ(model::config_from_json(model::config_to_json(p)).euclidean_frame, dsc::EdgeFrame::Polar);
  EXPECT_THROW(model::config_from_json("[1, 2"), dsc::Error);
}

TEST(Config, LayoutPoolingRoundTripAndValidation) {
  NetworkConfig c;
  // The paper's network writes no layout keys (its model files keep their bytes) and reads
  // back without layout pooling.
  EXPECT_EQ(model::config_to_json(c).find("layout"), std::string::npos);
  EXPECT_FALSE(model::config_from_json("{}").has_layout());
  EXPECT_EQ(c.fc_input_dim(), 16 * 128);
  c.layout_sectors = 8;
  c.layout_rings = 6;
  c.layout_width = 12;
  EXPECT_EQ(c.layout_cells(), 48);
  EXPECT_EQ(c.fc_input_dim(), 16 * 128 + 48 * 12);
  const auto back = model::config_from_json(model::config_to_json(c));
  EXPECT_EQ(back.layout_sectors, 8);
  EXPECT_EQ(back.layout_rings, 6);
  EXPECT_EQ(back.layout_width, 12);
  EXPECT_THROW(model::config_from_json("{\"layout_sectors\": 8, \"layout_rings\": 0}"), dsc::Error);
  // The segment height input: no key when off, so the paper's files keep their bytes.
  EXPECT_EQ(model::config_to_json(NetworkConfig{}).find("max_height"), std::string::npos);
  EXPECT_FALSE(model::config_from_json("{}").has_max_height());
  NetworkConfig h;
  h.max_height_unit = 2.5f;
  EXPECT_EQ(h.euclidean_input_dim(), 4);
  EXPECT_EQ(model::config_from_json(model::config_to_json(h)).max_height_unit, 2.5f);
  EXPECT_THROW(model::config_from_json("{\"max_height_unit\": -1}"), dsc::Error);
  // The polar frame takes the height too (a 4th, yaw-invariant input).
  EXPECT_EQ(model::config_from_json("{\"max_height_unit\": 2, \"euclidean_frame\": \"polar\"}").euclidean_input_dim(), 4);
  // The Fourier layout readout: a key only when not the grid; (S/2+1) x R x W magnitudes.
  NetworkConfig f;
  f.layout_sectors = 24;
  f.layout_rings = 12;
  f.layout_width = 8;
  EXPECT_EQ(model::config_to_json(f).find("layout_readout"), std::string::npos);
  f.layout_readout = dsc::LayoutReadout::Fourier;
  EXPECT_EQ(f.layout_output_dim(), 13 * 12 * 8);
  EXPECT_EQ(f.fc_input_dim(), 16 * 128 + 13 * 12 * 8);
  EXPECT_EQ(model::config_from_json(model::config_to_json(f)).layout_readout, dsc::LayoutReadout::Fourier);
  // With the rings' relative phase: frequencies 1 .. 6, 11 ring pairs, real and imaginary parts.
  EXPECT_EQ(f.phase_frequencies(), 0);
  f.layout_readout = dsc::LayoutReadout::FourierPhase;
  EXPECT_EQ(f.phase_frequencies(), 6);
  EXPECT_EQ(f.layout_output_dim(), (13 * 12 + 2 * 6 * 11) * 8);
  EXPECT_EQ(model::config_from_json(model::config_to_json(f)).layout_readout, dsc::LayoutReadout::FourierPhase);
  EXPECT_EQ(dsc::layout_readout_from_string("fourier-phase"), dsc::LayoutReadout::FourierPhase);
  EXPECT_THROW(model::config_from_json("{\"layout_sectors\": 8, \"layout_rings\": 6, \"layout_readout\": \"fft\"}"),
               dsc::Error);
  EXPECT_THROW(model::config_from_json("{\"layout_sectors\": -1, \"layout_rings\": -1}"), dsc::Error);
  EXPECT_THROW(model::config_from_json("{\"layout_sectors\": 8, \"layout_rings\": 6, \"layout_width\": 0}"),
               dsc::Error);
}

TEST(Graph, HeightCappedAtAnElevationIsTheSameForEverySensorFieldOfView) {
  NetworkConfig c;
  c.max_height_unit = 2.f;
  auto f = dsc::SegmentFeatures::empty(c.features.segmentation.num_sectors, c.features.segmentation.num_rings);
  // Two segments: a facade at 10 m whose highest point is 3 m up (a VLP-16 sees it), and a kerb
  // at 20 m, 1.5 m below the sensor (under any cap).
  const std::size_t a = 0, b = 5;
  const float ca[3] = {10.f, 0.f, 1.f}, cb[3] = {0.f, 20.f, -1.6f};
  for (int d = 0; d < 3; ++d) {
    f.centroids[3 * a + d] = ca[d];
    f.centroids[3 * b + d] = cb[d];
    f.eigenvalues[3 * a + d] = f.eigenvalues[3 * b + d] = 0.1f * static_cast<float>(3 - d);
  }
  f.max_z[a] = 3.f;
  f.max_z[b] = -1.5f;
  f.counts[a] = f.counts[b] = 10;
  f.mask[a] = f.mask[b] = 1;
  EXPECT_EQ(model::build_graph(f, c).height, (std::vector<float>{1.5f, -0.75f}));
  c.max_height_elevation_deg = 2.f;
  const auto g = model::build_graph(f, c);
  ASSERT_EQ(g.height.size(), 2u);
  EXPECT_NEAR(g.height[0], 10.0 * std::tan(2.0 * M_PI / 180) / 2, 1e-6);
  EXPECT_FLOAT_EQ(g.height[1], -0.75f);
  // A key only when on.
  EXPECT_EQ(model::config_to_json(NetworkConfig{}).find("max_height_elevation"), std::string::npos);
  EXPECT_EQ(model::config_from_json(model::config_to_json(c)).max_height_elevation_deg, 2.f);
  EXPECT_THROW(model::config_from_json("{\"max_height_unit\": 2, \"max_height_elevation_deg\": 95}"), dsc::Error);
}

TEST(Layout, CellsOfHandPlacedCentroids) {
  NetworkConfig c;
  c.layout_sectors = 4;  // 90 degree sectors from the x axis
  c.layout_rings = 3;    // bands [0, 1/3), [1/3, 2/3), [2/3, ...) of Lmax
  auto cell = [&](double az_deg, double r) {
    const double a = az_deg * M_PI / 180.0;
    return model::layout_cell(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), c);
  };
  EXPECT_EQ(cell(10, 0.1), 0);        // sector 0, ring 0
  EXPECT_EQ(cell(10, 0.5), 1);        // sector 0, ring 1
  EXPECT_EQ(cell(100, 0.9), 3 + 2);   // sector 1, ring 2
  EXPECT_EQ(cell(-10, 0.1), 3 * 3);   // azimuth 350 degrees: sector 3
  EXPECT_EQ(cell(190, 0.5), 2 * 3 + 1);
  EXPECT_EQ(cell(45, 1.4), 2);        // beyond Lmax: the last band
  EXPECT_EQ(model::layout_cell(0.f, 0.f, c), 0);
  EXPECT_EQ(model::layout_cell(0.f, -0.5f, c), 3 * 3 + 1);  // exactly 270 degrees
  EXPECT_THROW(model::layout_cell(std::nanf(""), 0.f, c), dsc::Error);
}

TEST(Layout, PoolIsThePerCellMaximumWithItsGradient) {
  // Two samples, four nodes, two channels, three cells.
  auto h = torch::tensor({1.f, -2.f, 3.f, -1.f, 0.5f, 4.f, -7.f, -8.f,  //
                          2.f, 2.f, -3.f, 5.f, 9.f, 9.f, 1.f, 1.f})
               .reshape({2, 4, 2})
               .requires_grad_(true);
  auto cells = torch::tensor({0, 0, 2, -1, 1, 1, -1, 1}, torch::kInt64).reshape({2, 4});
  const auto out = model::layout_pool(h, cells, 3);
  ASSERT_EQ(out.sizes(), (std::vector<std::int64_t>{2, 6}));
  // Sample 0: cell 0 = max(node 0, node 1) = (3, -1); cell 1 empty = 0; cell 2 = node 2.
  // Sample 1: cell 0 empty; cell 1 = max(nodes 0, 1, 3) = (2, 5); cell 2 empty (node 2 is -1).
  const std::vector<float> want = {3, -1, 0, 0, 0.5f, 4, 0, 0, 2, 5, 0, 0};
  EXPECT_EQ(row(out.reshape({1, 12}), 0), want);
  (out * torch::arange(1, 13, torch::kFloat32).reshape({2, 6})).sum().backward();
  // Each output's weight goes to its arg-max node only (ties: the first node).
  const std::vector<float> grad = {0, 0, 1, 2, 5, 6, 0, 0,  //
                                   9, 0, 0, 10, 0, 0, 0, 0};
  EXPECT_EQ(row(h.grad().reshape({1, 16}), 0), grad);
}

TEST_P(ModelTest, DescriptorIsA256dUnitVector) {
  ASSERT_GT(graph.num_nodes, 100);
  const auto d = fast->forward(graph);
  ASSERT_EQ(d.size(), 256u);
  EXPECT_NEAR(norm(d), 1.f, 1e-5f);
  auto m = model::make_method(*net);
  const auto desc = m.describe(synthetic_scene(7));
  EXPECT_EQ(desc.rows, 1u);
  EXPECT_EQ(desc.cols, 256u);
  EXPECT_EQ(desc.values, d);
  EXPECT_EQ(desc.key, d);
  EXPECT_EQ(m.name(), "dsc");
  EXPECT_TRUE(m.retrieval().key_is_final);
}

TEST_P(ModelTest, FastPathEqualsTorchPathAndReference) {
  const auto batch = model::collate(std::vector<model::GraphInput>{graph});
  torch::NoGradGuard ng;
  const auto t = net->forward(batch);
  const auto r = net->forward_reference(batch);
  expect_near(fast->forward(graph), row(t, 0), 1e-5f);
  expect_near(row(r, 0), row(t, 0), 1e-5f);
}

TEST_P(ModelTest, BatchedForwardEqualsSingleForward) {
  std::vector<model::GraphInput> graphs;
  for (std::uint64_t seed : {7u, 8u, 9u})
    graphs.push_back(model::build_graph(dsc::compute_segment_features(synthetic_scene(seed), config.features), config));
  ASSERT_NE(graphs[0].num_nodes, graphs[1].num_nodes);
  torch::NoGradGuard ng;
  const auto batched = net->forward(model::collate(graphs));
  for (std::size_t i = 0; i < graphs.size(); ++i) {
    const auto single = net->forward(model::collate(std::vector<model::GraphInput>{graphs[i]}));
    expect_near(row(batched, static_cast<std::int64_t>(i)), row(single, 0), 1e-5f);
    expect_near(row(batched, static_cast<std::int64_t>(i)), fast->forward(graphs[i]), 1e-5f);
  }
}

TEST_P(ModelTest, GradientsReachEveryParameter) {
  const auto out = net->forward(model::collate(std::vector<model::GraphInput>{graph}));
  EXPECT_TRUE(out.requires_grad());
  (out * torch::arange(256, torch::kFloat32)).sum().backward();
  for (const auto& p : net->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<float>(), 0.f) << p.key();
  }
}

TEST_P(ModelTest, InvariantToTheOrderOfNodes) {
  const auto base = fast->forward(graph);
  std::vector<int> perm(static_cast<std::size_t>(graph.num_nodes));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(3));
  const auto p = permute(graph, perm);
  expect_near(fast->forward(p), base, 1e-5f);
  torch::NoGradGuard ng;
  expect_near(row(net->forward(model::collate(std::vector<model::GraphInput>{p})), 0), base, 1e-5f);
}

TEST_P(ModelTest, UnchangedByEmptySegmentsAndPadding) {
  const auto base = fast->forward(graph);
  // Invalid segments with arbitrary contents are not nodes.
  dsc::SegmentFeatures f = features;
  int changed = 0;
  for (std::size_t s = 0; s < f.mask.size(); ++s)
    if (!f.mask[s]) {
      f.centroids[3 * s] = 1000.f + static_cast<float>(s);
      f.eigenvalues[3 * s] = 5.f;
      f.counts[s] = 2;
      f.max_z[s] = 40.f;
      ++changed;
    }
  ASSERT_GT(changed, 0);
  EXPECT_EQ(fast->forward(model::build_graph(f, config)), base);
  // Masked padding nodes in a batch.
  torch::NoGradGuard ng;
  auto padded = model::collate(std::vector<model::GraphInput>{graph}, graph.num_nodes + 300);
  padded.euclidean.index_put_({0, torch::indexing::Slice(graph.num_nodes)}, 7.f);
  if (padded.height.defined()) padded.height.index_put_({0, torch::indexing::Slice(graph.num_nodes)}, 7.f);
  expect_near(row(net->forward(padded), 0), base, 1e-5f);
}

TEST_P(ModelTest, SegmentHeightIsAnInputOnlyWhenOn) {
  ASSERT_EQ(graph.height.size(), GetParam().height ? static_cast<std::size_t>(graph.num_nodes) : 0u);
  const auto base = fast->forward(graph);
  // Lift the highest point of every tenth valid segment by 1.5 m (a parked car's roof on the
  // ground): centroids, eigenvalues and both kNN graphs stay as they are.
  dsc::SegmentFeatures f = features;
  int valid = 0;
  for (std::size_t s = 0; s < f.mask.size(); ++s)
    if (f.mask[s] && valid++ % 10 == 0) f.max_z[s] += 1.5f;
  const auto g = model::build_graph(f, config);
  EXPECT_EQ(g.knn_euclidean, graph.knn_euclidean);
  EXPECT_EQ(g.euclidean, graph.euclidean);
  const auto d = fast->forward(g);
  if (!GetParam().height) {
    EXPECT_EQ(d, base);
    return;
  }
  for (std::size_t i = 0; i < g.height.size(); ++i)  // nodes are the valid segments in order
    EXPECT_FLOAT_EQ(g.height[i], graph.height[i] + (i % 10 == 0 ? 0.75f : 0.f));  // 1.5 m in 2 m units
  float moved = 0.f;
  for (std::size_t i = 0; i < d.size(); ++i) moved = std::max(moved, std::abs(d[i] - base[i]));
  EXPECT_GT(moved, 1e-3f);
  torch::NoGradGuard ng;
  expect_near(row(net->forward(model::collate(std::vector<model::GraphInput>{g})), 0), d, 1e-5f);
  // A batch must carry heights for a height network, and all its graphs or none.
  model::GraphInput bare = g;
  bare.height.clear();
  EXPECT_THROW(net->forward(model::collate(std::vector<model::GraphInput>{bare})), dsc::Error);
  EXPECT_THROW(model::collate(std::vector<model::GraphInput>{g, bare}), dsc::Error);
  EXPECT_THROW(fast->forward(bare), dsc::Error);
}

TEST_P(ModelTest, FewAndNoNodes) {
  dsc::SegmentFeatures f = features;
  int kept = 0;
  for (auto& m : f.mask)
    if (m && ++kept > 3) m = 0;
  const auto g = model::build_graph(f, config);
  ASSERT_EQ(g.num_nodes, 3);
  const auto d = fast->forward(g);
  EXPECT_NEAR(norm(d), 1.f, 1e-5f);
  torch::NoGradGuard ng;
  expect_near(row(net->forward(model::collate(std::vector<model::GraphInput>{g})), 0), d, 1e-5f);
  // An empty scan still gives a unit descriptor (the FC bias direction).
  auto m = model::make_method(*net);
  const auto e = m.describe(PointCloud{});
  EXPECT_NEAR(norm(e.values), 1.f, 1e-5f);
  expect_near(row(net->forward(model::collate(std::vector<model::GraphInput>{model::GraphInput{0, config.k_euclidean, config.k_eigen, {}, {}, {}, {}, {}, {}}})), 0),
              e.values, 1e-5f);
}

// Segment features turned about z by `yaw` (centroids only: eigenvalues do not change).
dsc::SegmentFeatures rotated(const dsc::SegmentFeatures& f, double yaw) {
  dsc::SegmentFeatures r = f;
  const float c = static_cast<float>(std::cos(yaw)), s = static_cast<float>(std::sin(yaw));
  for (std::size_t i = 0; i < f.mask.size(); ++i) {
    const float x = f.centroids[3 * i], y = f.centroids[3 * i + 1];
    r.centroids[3 * i] = c * x - s * y;
    r.centroids[3 * i + 1] = s * x + c * y;
  }
  return r;
}

TEST_P(ModelTest, PolarFrameIsExactlyYawInvariant) {
  const auto base = fast->forward(graph);
  float worst = 0;
  // With the Fourier layout readout the descriptor is invariant to turns by whole layout sectors
  // (here 8: 45 deg); other turns move nodes between cells (next test).
  const bool fourier = GetParam().fourier;
  const std::vector<double> yaws = fourier ? std::vector<double>{M_PI / 4, 3 * M_PI / 4, M_PI, -M_PI / 2}
                                           : std::vector<double>{0.3, 1.7, 3.14159, -2.2};
  for (double yaw : yaws) {
    const auto g = model::build_graph(rotated(features, yaw), config);
    const auto d = fast->forward(g);
    torch::NoGradGuard ng;
    expect_near(row(net->forward(model::collate(std::vector<model::GraphInput>{g})), 0), d, 1e-5f);
    worst = std::max(worst, max_abs_diff(d, base));
  }
  // Scale: how far apart the descriptors of two different scenes are.
  const auto other = fast->forward(model::build_graph(dsc::compute_segment_features(synthetic_scene(8), config.features), config));
  const float apart = max_abs_diff(other, base);
  // Measured: polar 2e-8 (float rounding), sensor 1.5e-4, other scene 1.6e-3 (a random network
  // maps every scene close to one direction).
  if (GetParam().frame == dsc::EdgeFrame::Polar)
    EXPECT_LE(worst, 1e-3f * apart);
  else
    EXPECT_GT(worst, 2e-2f * apart);  // the paper's network sees the heading
}

TEST_P(ModelTest, PolarFrameOnARotatedCloud) {
  // Turning the cloud by whole sectors (6 deg) moves every point to the same-shaped segment, so
  // the segments' point sets are the same up to float rounding of the rotation.
  const PointCloud cloud = synthetic_scene(7);
  auto m = model::make_method(*net);
  const auto base = m.describe(cloud).values;
  const auto other = m.describe(synthetic_scene(8)).values;
  const float apart = max_abs_diff(other, base);
  for (int sectors : GetParam().fourier ? std::vector<int>{15, 30} : std::vector<int>{7, 30}) {
    const double yaw = sectors * 6.0 * M_PI / 180.0;
    PointCloud r = cloud;
    for (auto& p : r.points) {
      const double x = p.x, y = p.y;
      p.x = static_cast<float>(std::cos(yaw) * x - std::sin(yaw) * y);
      p.y = static_cast<float>(std::sin(yaw) * x + std::cos(yaw) * y);
    }
    const auto d = m.describe(r).values;
    const float worst = max_abs_diff(d, base);
    if (GetParam().frame == dsc::EdgeFrame::Polar)
      EXPECT_LE(worst, 1e-2f * apart) << sectors << " sectors";
    else
      EXPECT_GT(worst, 2e-2f * apart) << sectors << " sectors";
  }
}

std::string variant_name(const ::testing::TestParamInfo<Variant>& p) {
  return std::string(dsc::to_string(p.param.frame)) + (p.param.layout ? "_layout" : "") +
         (p.param.height ? "_height" : "") + (p.param.fourier ? "_fourier" : "") +
         (p.param.phase ? "_phase" : "");
}
INSTANTIATE_TEST_SUITE_P(Frames, ModelTest,
                         ::testing::Values(Variant{dsc::EdgeFrame::Sensor, false}, Variant{dsc::EdgeFrame::Polar, false},
                                           Variant{dsc::EdgeFrame::Sensor, true},
                                           Variant{dsc::EdgeFrame::Sensor, true, true},
                                           Variant{dsc::EdgeFrame::Polar, true, true, true},
                                           Variant{dsc::EdgeFrame::Polar, true, true, true, true}),
                         variant_name);

// A grid of 8 sectors x 2 rings x 1 channel whose rings hold cos(2 pi (t - k_r) / 8): the same
// pattern, ring 1 turned by k sectors against ring 0.
torch::Tensor turned_rings(int k, int turn_both = 0) {
  auto g = torch::zeros({1, 8 * 2});
  for (int t = 0; t < 8; ++t)
    for (int r = 0; r < 2; ++r) {
      const int shift = (r == 1 ? k : 0) + turn_both;
      g[0][t * 2 + r] = static_cast<float>(std::cos(2 * M_PI * (t - shift) / 8.0));
    }
  return g;
}

TEST(Layout, FourierPhaseKeepsHowTheRingsAreTurnedAgainstEachOther) {
  NetworkConfig c;
  c.layout_sectors = 8;
  c.layout_rings = 2;
  c.layout_width = 1;
  c.layout_readout = dsc::LayoutReadout::FourierPhase;
  ASSERT_EQ(c.phase_frequencies(), 2);
  ASSERT_EQ(c.layout_output_dim(), 5 * 2 + 2 * 2 * 1);
  // X_0(1) = 4, X_1(1) = 4 exp(-i 2 pi k / 8): p = 16 exp(i 2 pi k / 8) read out as
  // p / sqrt(|p|) = 4 exp(i 2 pi k / 8); at f = 2 both rings are 0. Layout of the output:
  // magnitudes [f 0..4][r 0..1], then Re p (f = 1, 2), then Im p (f = 1, 2).
  const auto aligned = model::fourier_magnitude(turned_rings(0), c);
  const auto quarter = model::fourier_magnitude(turned_rings(2), c);
  const std::vector<float> magnitudes = {0, 0, 4, 4, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(aligned[0][i].item<float>(), magnitudes[static_cast<std::size_t>(i)], 1e-5f) << i;
    EXPECT_NEAR(quarter[0][i].item<float>(), magnitudes[static_cast<std::size_t>(i)], 1e-5f) << i;
  }
  // Ring by ring the two grids have the same magnitudes; the phase tells them apart.
  EXPECT_NEAR(aligned[0][10].item<float>(), 4.f, 1e-4f);
  EXPECT_NEAR(aligned[0][12].item<float>(), 0.f, 1e-4f);
  EXPECT_NEAR(quarter[0][10].item<float>(), 0.f, 1e-4f);
  EXPECT_NEAR(quarter[0][12].item<float>(), 4.f, 1e-4f);
  for (int i : {11, 13}) {
    EXPECT_NEAR(aligned[0][i].item<float>(), 0.f, 1e-4f);
    EXPECT_NEAR(quarter[0][i].item<float>(), 0.f, 1e-4f);
  }
  // Turning the whole grid by whole sectors changes nothing.
  for (int turn : {1, 3, 6})
    EXPECT_LT((model::fourier_magnitude(turned_rings(2, turn), c) - quarter).abs().max().item<float>(), 1e-5f) << turn;
  // Plain Fourier readout: the first 10 values, the same for both grids.
  c.layout_readout = dsc::LayoutReadout::Fourier;
  EXPECT_LT((model::fourier_magnitude(turned_rings(0), c) - model::fourier_magnitude(turned_rings(2), c)).abs().max().item<float>(),
            1e-5f);
  // The gradient stays finite where p vanishes (an empty grid).
  c.layout_readout = dsc::LayoutReadout::FourierPhase;
  auto zero = torch::zeros({1, 16}, torch::requires_grad());
  model::fourier_magnitude(zero, c).sum().backward();
  EXPECT_TRUE(torch::isfinite(zero.grad()).all().item<bool>());
}

TEST(Method, RandomInitIsDeterministicFromTheSeed) {
  const PointCloud cloud = synthetic_scene(11);
  const auto a = DscMethod::random_init(5).describe(cloud);
  const auto b = DscMethod::random_init(5).describe(cloud);
  const auto c = DscMethod::random_init(6).describe(cloud);
  EXPECT_EQ(a.values, b.values);
  EXPECT_NE(a.values, c.values);
}

TEST(Method, RelativeYawOfATurnedScan) {
  // b's points are a's turned by +t about z, so b's sensor is turned by -t in a's frame.
  const auto m = DscMethod::random_init(3);
  const PointCloud cloud = synthetic_scene(7);
  const auto a = m.describe(cloud);
  ASSERT_EQ(a.aux.size(), 1200u);
  for (double deg : {0.0, 6.0, 37.0, -100.0, 180.0, 123.4}) {
    const auto b = m.describe(dsc::test::rotated_z(cloud, deg));
    const auto yaw = m.relative_yaw(a, b);
    ASSERT_TRUE(yaw.has_value()) << deg;
    double err = *yaw * 180 / M_PI + deg;
    err -= 360.0 * std::round(err / 360.0);
    EXPECT_LE(std::abs(err), 2.0) << deg << " deg turned, estimated " << *yaw * 180 / M_PI;
  }
  // Whole sectors (6 deg): the same image, shifted; the refinement stays within a quarter sector.
  EXPECT_NEAR(*m.relative_yaw(a, m.describe(dsc::test::rotated_z(cloud, 5 * 6.0))), -30.0 * M_PI / 180,
              1.5 * M_PI / 180);
  // The yaw signature is the max-height image of the segments.
  dsc::SegmentFeatures f;
  f.num_sectors = 2;
  f.num_rings = 2;
  f.max_z = {-1.f, 0.f, -3.f, 1.5f};
  f.counts = {3, 0, 5, 1};
  EXPECT_EQ(DscMethod::yaw_signature(f), (std::vector<float>{1.f, 0.f, 0.f, 3.5f}));
  // No signature (a descriptor from elsewhere): no estimate.
  dsc::Descriptor bare = a;
  bare.aux.clear();
  EXPECT_FALSE(m.relative_yaw(a, bare).has_value());
}

TEST(Method, CanonicalHeadingTurnsWithTheScan) {
  const PointCloud cloud = synthetic_scene(7);
  const double h = DscMethod::canonical_heading(cloud);
  for (double deg : {13.0, 77.0, -40.0}) {
    double d = DscMethod::canonical_heading(dsc::test::rotated_z(cloud, deg)) - h - deg * M_PI / 180;
    d -= M_PI * std::round(d / M_PI);  // an axis: defined mod pi
    EXPECT_NEAR(d, 0.0, 1e-5) << deg;
  }
  // Points along the line y = x (3-60 m) have the axis pi / 4; nearer, farther and NaN points
  // are not counted.
  PointCloud line;
  for (float t : {3.f, 10.f, 20.f, 40.f}) line.points.push_back({t, t, 0.f, 0.f});
  line.points.push_back({1.f, 0.f, 0.f, 0.f});
  line.points.push_back({0.f, 100.f, 0.f, 0.f});
  line.points.push_back({std::nanf(""), 1.f, 0.f, 0.f});
  EXPECT_NEAR(DscMethod::canonical_heading(line), M_PI / 4, 1e-12);
  EXPECT_EQ(DscMethod::canonical_heading(PointCloud{}), 0.0);

  // With the canonical turn the yaw-invariant network gives one descriptor at any heading, and
  // the relative yaw still refers to the scans as given.
  NetworkConfig c;
  c.euclidean_frame = dsc::EdgeFrame::Polar;
  c.layout_sectors = 24;
  c.layout_rings = 12;
  c.layout_width = 8;
  c.layout_readout = dsc::LayoutReadout::Fourier;
  const auto plain = DscMethod::random_init(4, c);
  const auto canon = plain.with_canonical_heading(true);
  EXPECT_EQ(canon.name(), "dsc-canon");
  const auto a = canon.describe(cloud);
  ASSERT_EQ(a.aux.size(), 1201u);
  const auto far = plain.describe(synthetic_scene(8));
  const double apart = -plain.similarity(plain.describe(cloud), far);
  for (double deg : {7.0, 33.3, -101.0}) {
    const auto b = canon.describe(dsc::test::rotated_z(cloud, deg));
    EXPECT_LT(-canon.similarity(a, b), 1e-3 * apart) << deg;
    double err = *canon.relative_yaw(a, b) * 180 / M_PI + deg;
    err -= 360.0 * std::round(err / 360.0);
    EXPECT_LE(std::abs(err), 2.0) << deg;
  }
  // The file says what describe does.
  const auto dir = dsc::test::temp_dir("canonical");
  NetworkConfig on = c;
  on.canonical_heading = true;
  DscMethod::random_init(4, on).save(dir / "m.pt");
  const auto loaded = DscMethod::load(dir / "m.pt");
  EXPECT_TRUE(loaded.canonical());
  EXPECT_EQ(loaded.name(), "dsc");
  EXPECT_EQ(loaded.describe(cloud).values, a.values);
  EXPECT_EQ(loaded.with_canonical_heading(false).name(), "dsc-nocanon");
}

TEST(Method, SimilarityIsMinusL2) {
  const auto m = DscMethod::random_init(1);
  const auto a = m.describe(synthetic_scene(1));
  const auto b = m.describe(synthetic_scene(2));
  EXPECT_EQ(m.similarity(a, a), 0.0);
  double s = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) s += std::pow(static_cast<double>(a.values[i]) - b.values[i], 2);
  EXPECT_NEAR(m.similarity(a, b), -std::sqrt(s), 1e-12);
  EXPECT_LT(m.similarity(a, b), 0.0);
  dsc::Descriptor shorter = b;
  shorter.values.resize(10);
  EXPECT_THROW(m.similarity(a, shorter), dsc::Error);
}

// The signature-weighted similarity: -(L2 + w (1 - best column-shift score)) on hand-made
// signatures, a whole-sector turn of the signature costing nothing, and the names.
TEST(Method, SignatureWeightedSimilarity) {
  const auto m = DscMethod::random_init(1);
  const auto w = m.with_signature_weight(0.5);
  EXPECT_EQ(w.name(), "dsc-sig50");
  EXPECT_EQ(m.with_yaw_hypotheses(12).with_signature_weight(1.25).name(), "dsc-yaw12-sig125");
  EXPECT_FALSE(w.retrieval().key_is_final);  // candidates are re-ranked by the fused similarity
  EXPECT_TRUE(m.retrieval().key_is_final);
  EXPECT_THROW(m.with_signature_weight(-1.0), dsc::Error);

  const auto a = m.describe(synthetic_scene(1));
  auto b = m.describe(synthetic_scene(2));
  ASSERT_EQ(a.aux.size(), 1200u);  // 60 sectors x 20 rings, sector-major
  {
    // Two different scenes: 1 - the best over shifts k of the mean over the sectors j non-empty
    // in both of cos(a_j, b_(j-k) mod 60), written out sector by sector.
    auto column = [](const dsc::Descriptor& d, int c, int r) { return double(d.aux[static_cast<std::size_t>(c * 20 + r)]); };
    double best = -2.0;
    for (int k = 0; k < 60; ++k) {
      double sum = 0.0;
      int count = 0;
      for (int j = 0; j < 60; ++j) {
        const int jb = (j - k + 60) % 60;
        double dot = 0.0, na = 0.0, nb = 0.0;
        for (int r = 0; r < 20; ++r) {
          dot += column(a, j, r) * column(b, jb, r);
          na += column(a, j, r) * column(a, j, r);
          nb += column(b, jb, r) * column(b, jb, r);
        }
        if (na * nb == 0.0) continue;
        sum += dot / std::sqrt(na * nb);
        ++count;
      }
      if (count) best = std::max(best, sum / count);
    }
    ASSERT_GT(best, 0.0);
    ASSERT_TRUE(w.signature_distance(a, b).has_value());
    EXPECT_DOUBLE_EQ(*w.signature_distance(a, b), 1.0 - best);
  }
  // b's signature: a's turned by 7 whole sectors, so the best shift matches it exactly.
  std::vector<float> turned(1200);
  for (int c = 0; c < 60; ++c)
    for (int r = 0; r < 20; ++r) turned[static_cast<std::size_t>(((c + 7) % 60) * 20 + r)] = a.aux[static_cast<std::size_t>(c * 20 + r)];
  b.aux = turned;
  ASSERT_TRUE(w.signature_distance(a, b).has_value());
  EXPECT_NEAR(*w.signature_distance(a, b), 0.0, 1e-12);
  EXPECT_NEAR(w.similarity(a, b), m.similarity(a, b), 1e-12);

  // p's sector 0 holds rings (1, 0), q's (1, 1), every other sector is empty: the one common
  // sector (shift 0) has cosine 1 / sqrt 2, no other shift has a common sector.
  dsc::Descriptor p = a, q = a;
  std::fill(p.aux.begin(), p.aux.end(), 0.f);
  std::fill(q.aux.begin(), q.aux.end(), 0.f);
  p.aux[0] = 1.f;
  q.aux[0] = 1.f;
  q.aux[1] = 1.f;
  EXPECT_NEAR(*w.signature_distance(p, q), 1.0 - 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(w.similarity(p, q), -0.5 * (1.0 - 1.0 / std::sqrt(2.0)), 1e-12);  // same values: L2 0
  // No common non-empty sector or no signature: the farthest signature distance (2).
  std::fill(q.aux.begin(), q.aux.end(), 0.f);
  EXPECT_FALSE(w.signature_distance(p, q).has_value());
  EXPECT_NEAR(w.similarity(p, q), -1.0, 1e-12);
  q.aux.clear();
  EXPECT_NEAR(w.similarity(p, q), -1.0, 1e-12);

  // The weight goes into the model file (the network is the same: the same descriptors), and a
  // file's weight is what plain "dsc" uses; out-of-range weights are refused at load.
  const auto dir = dsc::test::temp_dir("signature_weight");
  w.save(dir / "w.dscm");
  m.save(dir / "plain.dscm");
  const auto loaded = DscMethod::load(dir / "w.dscm");
  EXPECT_EQ(loaded.signature_weight(), 0.5);
  EXPECT_EQ(loaded.name(), "dsc");
  EXPECT_EQ(loaded.with_signature_weight(0.0).name(), "dsc-nosig");
  EXPECT_EQ(loaded.describe(synthetic_scene(1)).values, a.values);
  EXPECT_NEAR(loaded.similarity(p, q), -1.0, 1e-12);
  EXPECT_EQ(DscMethod::load(dir / "plain.dscm").signature_weight(), 0.0);
  EXPECT_EQ(model::config_from_json(model::config_to_json(loaded.config())).signature_weight, 0.5f);
  EXPECT_EQ(model::config_to_json(m.config()).find("signature_weight"), std::string::npos);  // 0: not written
  for (const char* bad : {"11", "-0.5", "\"x\""})
    EXPECT_THROW(model::config_from_json(std::string("{\"signature_weight\": ") + bad + "}"), dsc::Error) << bad;
}

// The verification gate (NetworkConfig::loop_threshold) travels in the model file, belongs to
// the file's similarity (another signature weight, canonical heading or yaw hypotheses has none),
// is not written when absent, and out-of-range values are refused.
TEST(Method, LoopThresholdTravelsInTheModelFile) {
  const auto m = DscMethod::random_init(1);
  EXPECT_FALSE(m.loop_threshold());
  EXPECT_EQ(model::config_to_json(m.config()).find("loop_threshold"), std::string::npos);
  const auto g = m.with_loop_threshold(0.6);
  ASSERT_TRUE(g.loop_threshold());
  EXPECT_EQ(*g.loop_threshold(), 0.6);
  EXPECT_EQ(g.name(), "dsc");
  const auto dir = dsc::test::temp_dir("loop_threshold");
  g.save(dir / "g.dscm");
  const auto loaded = DscMethod::load(dir / "g.dscm");
  ASSERT_TRUE(loaded.loop_threshold());
  EXPECT_EQ(*loaded.loop_threshold(), double(0.6f));
  EXPECT_EQ(loaded.config().loop_threshold, 0.6f);
  EXPECT_EQ(model::config_from_json(model::config_to_json(loaded.config())).loop_threshold, 0.6f);
  EXPECT_EQ(loaded.describe(synthetic_scene(1)).values, m.describe(synthetic_scene(1)).values);
  // Another similarity has no gate; the file's own keeps it.
  EXPECT_FALSE(loaded.with_signature_weight(0.5).loop_threshold());
  EXPECT_FALSE(loaded.with_yaw_hypotheses(12).loop_threshold());
  EXPECT_FALSE(loaded.with_canonical_heading(true).loop_threshold());
  EXPECT_EQ(loaded.with_signature_weight(0.0).loop_threshold(), loaded.loop_threshold());
  EXPECT_EQ(loaded.with_yaw_hypotheses(1).loop_threshold(), loaded.loop_threshold());
  // Infinity removes it, also from a saved file.
  const auto open = loaded.with_loop_threshold(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(open.loop_threshold());
  open.save(dir / "open.dscm");
  EXPECT_FALSE(DscMethod::load(dir / "open.dscm").loop_threshold());
  EXPECT_TRUE(std::isinf(DscMethod::load(dir / "open.dscm").config().loop_threshold));
  for (double bad : {0.0, -1.0, 22.5, std::numeric_limits<double>::quiet_NaN()})
    EXPECT_THROW(m.with_loop_threshold(bad), dsc::Error) << bad;
  EXPECT_EQ(*m.with_loop_threshold(NetworkConfig::kMaxLoopThreshold).loop_threshold(), 22.0);
  for (const char* bad : {"0", "-0.5", "23", "\"x\""})
    EXPECT_THROW(model::config_from_json(std::string("{\"loop_threshold\": ") + bad + "}"), dsc::Error) << bad;
  EXPECT_EQ(model::config_from_json("{\"loop_threshold\": 0.5}").loop_threshold, 0.5f);
  std::filesystem::remove_all(dir);
}

TEST(Method, YawHypothesesRowsAreTheTurnedDescriptors) {
  const auto one = DscMethod::random_init(4);
  const auto four = one.with_yaw_hypotheses(4);
  EXPECT_EQ(one.name(), "dsc");
  EXPECT_EQ(four.name(), "dsc-yaw4");
  EXPECT_EQ(four.yaw_hypotheses(), 4);
  EXPECT_THROW(one.with_yaw_hypotheses(0), dsc::Error);
  const auto f = dsc::compute_segment_features(synthetic_scene(5), one.config().features);
  const auto d = four.describe_features(f);
  ASSERT_EQ(d.rows, 4u);
  ASSERT_EQ(d.cols, 256u);
  ASSERT_EQ(d.values.size(), 4u * 256u);
  const auto plain = one.describe_features(f).values;
  // Row 0 is the scan as it is, bit for bit, and it is the key.
  EXPECT_EQ(std::vector<float>(d.values.begin(), d.values.begin() + 256), plain);
  EXPECT_EQ(d.key, plain);
  for (int r = 1; r < 4; ++r) {
    const auto turned = one.describe_features(rotated(f, r * M_PI / 2)).values;
    const std::vector<float> row(d.values.begin() + 256 * r, d.values.begin() + 256 * (r + 1));
    EXPECT_LE(max_abs_diff(row, turned), 1e-5f) << "row " << r;
    EXPECT_GT(max_abs_diff(row, plain), 1e-4f) << "row " << r << " is not turned";
  }
}

TEST(Method, YawHypothesesMatchAReversedScan) {
  // The cloud turned by 180 degrees (30 whole sectors: the same segments, float rounding aside).
  // One hypothesis: far apart. Two: row 1 of one is the other turned back, so they meet.
  const PointCloud cloud = synthetic_scene(7);
  PointCloud reversed = cloud;
  for (auto& p : reversed.points) {
    p.x = -p.x;
    p.y = -p.y;
  }
  const auto one = DscMethod::random_init(2);
  const auto two = one.with_yaw_hypotheses(2);
  const double apart = -one.similarity(one.describe(cloud), one.describe(reversed));
  const auto a = two.describe(cloud), b = two.describe(reversed);
  const double near = -two.similarity(a, b);
  // Scale: a different scene.
  const double other = -one.similarity(one.describe(cloud), one.describe(synthetic_scene(8)));
  EXPECT_GT(apart, 0.1 * other);
  EXPECT_LT(near, 0.01 * apart);
  EXPECT_EQ(two.similarity(a, b), two.similarity(b, a));
  EXPECT_EQ(two.similarity(a, a), 0.0);
  // The best of the four comparisons, by hand.
  auto dist = [](const dsc::Descriptor& x, int rx, const dsc::Descriptor& y, int ry) {
    double s = 0;
    for (int i = 0; i < 256; ++i) s += std::pow(static_cast<double>(x.values[256 * rx + i]) - y.values[256 * ry + i], 2);
    return std::sqrt(s);
  };
  EXPECT_NEAR(near, std::min({dist(a, 0, b, 0), dist(a, 1, b, 0), dist(a, 0, b, 1)}), 1e-12);
  // One descriptor of each kind cannot be compared.
  EXPECT_THROW(two.similarity(a, one.describe(cloud)), dsc::Error);
}

TEST(Method, DescribeIsThreadSafe) {
  const auto m = DscMethod::random_init(3);
  const PointCloud c1 = synthetic_scene(1), c2 = synthetic_scene(2);
  const auto d1 = m.describe(c1), d2 = m.describe(c2);
  std::vector<std::vector<float>> r1(20), r2(20);
  std::thread t1([&] { for (auto& r : r1) r = m.describe(c1).values; });
  std::thread t2([&] { for (auto& r : r2) r = m.describe(c2).values; });
  t1.join();
  t2.join();
  for (const auto& r : r1) EXPECT_EQ(r, d1.values);
  for (const auto& r : r2) EXPECT_EQ(r, d2.values);
}

TEST(ModelFile, SaveLoadGivesBitIdenticalDescriptors) {
  const auto dir = dsc::test::temp_dir("model_file");
  NetworkConfig c;
  c.eigen_transform = dsc::EigenTransform::Ratios;
  c.k_euclidean = 10;
  const auto m = DscMethod::random_init(9, c);
  m.save(dir / "m.dscm");
  const auto back = DscMethod::load(dir / "m.dscm");
  EXPECT_EQ(back.config().k_euclidean, 10);
  EXPECT_EQ(back.config().eigen_transform, dsc::EigenTransform::Ratios);
  const PointCloud cloud = synthetic_scene(4);
  EXPECT_EQ(back.describe(cloud).values, m.describe(cloud).values);
  // The torch side reads the same file and computes the same function.
  auto net = model::load_network(dir / "m.dscm");
  EXPECT_EQ(model::serialize_network(*net), dsc::read_file(dir / "m.dscm"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename(), "m.dscm");  // no temporary left behind
  // With layout pooling: its configuration and weights travel in the file too.
  NetworkConfig l;
  l.layout_sectors = 8;
  l.layout_rings = 6;
  const auto ml = DscMethod::random_init(9, l);
  ml.save(dir / "l.dscm");
  const auto lback = DscMethod::load(dir / "l.dscm");
  EXPECT_EQ(lback.config().layout_cells(), 48);
  EXPECT_EQ(lback.describe(cloud).values, ml.describe(cloud).values);
  EXPECT_NE(lback.describe(cloud).values, DscMethod::random_init(9).describe(cloud).values);
  // With the segment height input: its unit and the 4-input first layer travel too.
  NetworkConfig h = l;
  h.max_height_unit = 4.f;
  const auto mh = DscMethod::random_init(9, h);
  mh.save(dir / "h.dscm");
  const auto hback = DscMethod::load(dir / "h.dscm");
  EXPECT_EQ(hback.config().max_height_unit, 4.f);
  EXPECT_EQ(hback.describe(cloud).values, mh.describe(cloud).values);
  EXPECT_EQ(model::load_network(dir / "h.dscm")->euclidean_layers[0]->linear->weight.size(1), 8);
  std::filesystem::remove_all(dir);
}

TEST(ModelFile, BadFilesAreClearErrors) {
  const auto dir = dsc::test::temp_dir("model_bad");
  model::DscNet net{NetworkConfig{}};
  net->reset_parameters(1);
  const std::string good = model::serialize_network(*net);
  auto expect_error = [&](const std::string& bytes, const std::string& what) {
    dsc::write_file_atomic(dir / "bad", bytes);
    try {
      DscMethod::load(dir / "bad");
      ADD_FAILURE() << "no error for " << what;
    } catch (const dsc::Error& e) {
      EXPECT_EQ(e.kind(), dsc::Error::Kind::BadInput) << what;
      EXPECT_NE(std::string(e.what()).find((dir / "bad").string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(good.substr(0, good.size() / 2), "truncated");
  expect_error(good.substr(0, 10), "truncated");
  expect_error("", "magic");
  expect_error("PK\x03\x04 not ours", "magic");
  std::string flipped = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  expect_error(flipped, "checksum");
  std::string version = good;
  version[8] = 2;
  expect_error(version, "version 2");
  expect_error(good + "x", "trailing");
  // Valid container, weights that do not fit the configuration.
  auto blob = model::decode_model(good, "x");
  blob.tensors[0].shape = {blob.tensors[0].shape[1], blob.tensors[0].shape[0]};
  expect_error(model::encode_model(blob), "wrong shape");
  blob = model::decode_model(good, "x");
  blob.config.netvlad_clusters = 8;
  expect_error(model::encode_model(blob), "shape");
  blob = model::decode_model(good, "x");
  blob.tensors.pop_back();
  expect_error(model::encode_model(blob), "tensors");
  // A verification gate outside (0, kMaxLoopThreshold] under a valid checksum.
  for (float bad : {0.f, -1.f, 30.f}) {
    blob = model::decode_model(good, "x");
    blob.config.loop_threshold = bad;
    expect_error(model::encode_model(blob), "loop_threshold");
  }
  EXPECT_THROW(DscMethod::load(dir / "missing.dscm"), dsc::Error);
  // What a diverged training saves: NaN / inf weights under a valid checksum.
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    blob = model::decode_model(good, "x");
    blob.tensors[1].data[3] = bad;
    expect_error(model::encode_model(blob), "non-finite weight");
  }
  std::filesystem::remove_all(dir);
}

// Configs beyond the documented bounds are refused before anything is converted or allocated,
// with the field named (a crafted num_sectors of 2e9 used to end in bad_alloc).
TEST(ModelFile, ConfigBoundsAreCheckedBeforeAllocation) {
  auto expect_refused = [](const std::string& json, const std::string& what) {
    try {
      model::config_from_json(json);
      ADD_FAILURE() << "accepted " << json;
    } catch (const dsc::Error& e) {
      EXPECT_EQ(e.kind(), dsc::Error::Kind::BadInput);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_refused("{\"num_sectors\": 2000000000}", "num_sectors");
  expect_refused("{\"num_sectors\": 1e300}", "num_sectors");
  expect_refused("{\"num_rings\": -5}", "num_rings");
  expect_refused("{\"num_sectors\": 1024, \"num_rings\": 1024}", "segments");
  expect_refused("{\"max_range\": 1e39}", "max_range");
  expect_refused("{\"k_euclidean\": 100000}", "k_euclidean");
  expect_refused("{\"output_dim\": \"256\"}", "output_dim");
  expect_refused("{\"euclidean_widths\": [32, 100000]}", "euclidean_widths");
  expect_refused("{\"eigen_widths\": []}", "eigen_widths");
  expect_refused("{\"layout_sectors\": 100000, \"layout_rings\": 100000}", "layout_sectors");
  expect_refused("{\"netvlad_clusters\": 1024, \"euclidean_widths\": [4096], \"output_dim\": 65536}", "2^28");
  // The bounds hold the shipped network's values and the paper's.
  NetworkConfig big;
  big.layout_sectors = 24;
  big.layout_rings = 12;
  big.layout_width = 8;
  EXPECT_NO_THROW(model::config_from_json(model::config_to_json(big)));
  EXPECT_NO_THROW(model::config_from_json("{}"));
}

// Golden values: a fixed seed and a fixed scan. A change here means the network function, its
// initialisation or the feature pipeline changed: update the constants deliberately.
void expect_golden(const std::vector<float>& d, const float (&first)[8], float sum) {
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(d[static_cast<std::size_t>(i)], first[i], 1e-4f) << "value " << i;
  EXPECT_NEAR(std::accumulate(d.begin(), d.end(), 0.0f), sum, 1e-4f);
  std::printf("golden: {");
  for (int i = 0; i < 8; ++i) std::printf("%.6ff%s", static_cast<double>(d[static_cast<std::size_t>(i)]), i < 7 ? ", " : "");
  std::printf("}, sum %.6ff\n", static_cast<double>(std::accumulate(d.begin(), d.end(), 0.0f)));
}

TEST(Golden, SyntheticScene) {
  const auto d = DscMethod::random_init(2024).describe(synthetic_scene(7)).values;
  const float first[8] = {-0.093748f, -0.003555f, -0.019644f, -0.008950f, -0.012928f, 0.059054f, -0.112533f, -0.004908f};
  expect_golden(d, first, -0.485719f);
}

// Golden descriptors of the shipped DSC models on a fixed scan: each constant belongs to one
// model file (its dsc::hex16(dsc::fnv1a(bytes))); with another file that model's check is
// skipped, saying so. After replacing a model, the test prints its new line to paste here.
struct ShippedGolden {
  const char* file;
  const char* hash;
  float first[8];
  float sum;
};
constexpr ShippedGolden kShippedGolden[] = {
    {"dsc-default.dscm", "7cd1fc31cfa4e54a", {-0.010130f, 0.084035f, 0.010325f, 0.055322f, -0.031724f, 0.090635f, -0.045396f, -0.025548f}, -0.732792f},
    {"dsc-heading.dscm", "2be60fb083e3fa29", {-0.060200f, 0.073578f, 0.028883f, 0.089702f, -0.019961f, -0.009621f, 0.076336f, 0.035940f}, -0.655163f},
    {"dsc-paper.dscm", "61cdd96eb4bd93c8", {0.030709f, 0.121039f, -0.052216f, -0.102578f, -0.034325f, -0.073603f, -0.021627f, 0.008652f}, -1.035784f},
};

TEST(Golden, ShippedModels) {
  for (const char* file : {"dsc-default.dscm", "dsc-heading.dscm", "dsc-paper.dscm"}) {
    const auto path = dsc::test::source_dir() / "models" / file;
    const std::string hash = dsc::hex16(dsc::fnv1a(dsc::read_file(path)));
    const auto d = DscMethod::load(path).describe(synthetic_scene(7)).values;
    const float sum = std::accumulate(d.begin(), d.end(), 0.0f);
    std::printf("    {\"%s\", \"%s\", {", file, hash.c_str());
    for (int i = 0; i < 8; ++i) std::printf("%.6ff%s", double(d[static_cast<std::size_t>(i)]), i < 7 ? ", " : "");
    std::printf("}, %.6ff},\n", double(sum));
    const auto it = std::find_if(std::begin(kShippedGolden), std::end(kShippedGolden),
                                 [&](const ShippedGolden& g) { return std::string(g.file) == file && g.hash == hash; });
    if (it == std::end(kShippedGolden)) {
      ADD_FAILURE() << file << " (" << hash << ") has no golden line: a replaced model? paste the printed line";
      continue;
    }
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(d[static_cast<std::size_t>(i)], it->first[i], 1e-5f) << file << " value " << i;
    EXPECT_NEAR(sum, it->sum, 1e-4f) << file;
  }
}

TEST(Golden, Kitti00Frame0) {
  DSC_REQUIRE_SHARED_DATA();
  const auto path = dsc::test::shared_data() / "kitti/sequences/00/velodyne/000000.bin";
  const std::string bytes = dsc::read_file(path);
  PointCloud cloud;
  cloud.points.resize(bytes.size() / 16);
  std::memcpy(cloud.points.data(), bytes.data(), cloud.points.size() * 16);
  ASSERT_EQ(cloud.points.size(), 124668u);
  const auto d = DscMethod::random_init(2024).describe(cloud).values;
  const float first[8] = {-0.086164f, -0.014248f, -0.028735f, -0.015744f, -0.020826f, 0.057947f, -0.105559f, -0.004483f};
  expect_golden(d, first, -0.516668f);
}

}  // namespace
