// Tests of the PointNetVLAD baseline: input preparation on hand-made clouds, the network's
// output, the torch-free fast path against the LibTorch forward, the shipped model's golden
// descriptor, invariance to the point order, model file round trips and failures, the registry,
// the point augmentation and the point cache.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/pointnetvlad.hpp"
#include "dsc/train.hpp"
#include "fast_pnv.hpp"
#include "pointnetvlad_net.hpp"
#include "test_clouds.hpp"
#include "test_data.hpp"

namespace {

using dsc::PointCloud;
using dsc::PointNetVladConfig;
using dsc::PointNetVladInput;
using dsc::PointNetVladMethod;

// A flat ground at z = -1.7 on a 1 m grid (|x|, |y| <= 30, 2 m <= range <= 60 m) and a wall at
// x = 10, y in [-5, 5), z from -1.0 to 3.0: `wall` points in all.
PointCloud ground_and_wall(int wall) {
  PointCloud c;
  for (int x = -30; x <= 30; ++x)
    for (int y = -30; y <= 30; ++y)
      if (x * x + y * y >= 4) c.points.push_back({float(x), float(y), -1.7f, 0.f});
  for (int i = 0; i < wall; ++i)
    c.points.push_back({10.f, -5.f + 10.f * float(i) / float(wall), -1.f + 4.f * float(i % 97) / 97.f, 0.f});
  return c;
}

std::set<std::tuple<float, float, float>> rows(const std::vector<float>& v) {
  std::set<std::tuple<float, float, float>> s;
  for (std::size_t i = 0; i < v.size(); i += 3) s.insert({v[i], v[i + 1], v[i + 2]});
  return s;
}

PointNetVladConfig small_config() {
  PointNetVladConfig c;
  c.input.num_points = 256;
  c.mlp_widths = {16, 32};
  c.netvlad_clusters = 8;
  c.output_dim = 32;
  return c;
}

std::vector<float> random_input(int n, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::vector<float> v(3 * static_cast<std::size_t>(n));
  for (auto& x : v) x = static_cast<float>(g() >> 40) * (2.0f / 16777216.0f) - 1.f;
  return v;
}

// A prepared input of n points from a fixed formula (no randomness, no file): a spiral of walls
// in the network's scaled coordinates, |x|, |y| < 0.9, z in [-0.03, 0.07].
std::vector<float> spiral_input(int n) {
  std::vector<float> v;
  const double kTwoPi = 6.283185307179586;
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / n, a = kTwoPi * 37 * t, r = 0.1 + 0.8 * t;
    v.push_back(static_cast<float>(r * std::cos(a)));
    v.push_back(static_cast<float>(r * std::sin(a)));
    v.push_back(static_cast<float>(0.02 + 0.05 * std::sin(kTwoPi * 11 * t)));
  }
  return v;
}

std::vector<float> permuted_rows(const std::vector<float>& x, std::uint64_t seed) {
  const std::size_t n = x.size() / 3;
  std::vector<std::size_t> perm(n);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::mt19937_64 g(seed);
  std::shuffle(perm.begin(), perm.end(), g);
  std::vector<float> y(x.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < 3; ++k) y[3 * i + k] = x[3 * perm[i] + k];
  return y;
}

double max_gap(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double gap = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) gap = std::max(gap, double(std::abs(a[i] - b[i])));
  return gap;
}

TEST(PointNetVladInput, GroundLevelIsTheFlatGroundAndGroundPointsAreDropped) {
  const PointCloud c = ground_and_wall(5000);
  EXPECT_EQ(dsc::pointnetvlad_ground_level(c, {}), -1.7f);
  const auto in = dsc::pointnetvlad_input(c);
  ASSERT_EQ(in.size(), 3u * 4096u);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    EXPECT_EQ(in[i], 10.f * (1.f / 60.f));  // only wall points remain (scaled by 1 / 60 m)
    EXPECT_GE(in[i + 2] * 60.f, -1.0001f);  // none of the ground
  }
  EXPECT_EQ(rows(in).size(), 4096u);  // 4096 distinct points of the 5000
}

TEST(PointNetVladInput, FewerPointsThanNeededAreAllKeptAndRepeated) {
  const PointCloud c = ground_and_wall(10);
  const auto in = dsc::pointnetvlad_input(c);
  ASSERT_EQ(in.size(), 3u * 4096u);
  const auto distinct = rows(in);
  EXPECT_EQ(distinct.size(), 10u);
  // The first 10 rows are the 10 wall points in cloud order.
  for (int i = 0; i < 10; ++i) {
    const auto& p = c.points[c.points.size() - 10 + static_cast<std::size_t>(i)];
    EXPECT_EQ(in[3 * i + 1], p.y * (1.f / 60.f));
    EXPECT_EQ(in[3 * i + 2], p.z * (1.f / 60.f));
  }
}

TEST(PointNetVladInput, DeterministicFromTheSeed) {
  const PointCloud c = ground_and_wall(6000);
  PointNetVladInput a, b;
  b.seed = 2;
  EXPECT_EQ(dsc::pointnetvlad_input(c, a), dsc::pointnetvlad_input(c, a));
  EXPECT_NE(dsc::pointnetvlad_input(c, a), dsc::pointnetvlad_input(c, b));
  EXPECT_EQ(rows(dsc::pointnetvlad_input(c, a)).size(), 4096u);
}

TEST(PointNetVladInput, RangeLimitsAndEmptyClouds) {
  PointCloud c;
  c.points = {{70.f, 0.f, 1.f, 0.f}, {1.f, 0.f, 1.f, 0.f}, {std::nanf(""), 0.f, 1.f, 0.f}, {0.f, 30.f, 1.f, 0.f}};
  PointNetVladInput in;
  in.num_points = 4;
  const auto v = dsc::pointnetvlad_input(c, in);
  // Only (0, 30, 1) lies in [2, 60] m; it is its own ground cell's lowest point: the ground
  // level is 1, and 1 < 1 + 0.3 drops it too: nothing remains, all zeros.
  EXPECT_EQ(v, std::vector<float>(12, 0.f));
  in.ground_clearance = 0.f;
  const auto w = dsc::pointnetvlad_input(c, in);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(w[3 * i], 0.f);
    EXPECT_EQ(w[3 * i + 1], 0.5f);
    EXPECT_EQ(w[3 * i + 2], 1.f / 60.f);
  }
  EXPECT_EQ(dsc::pointnetvlad_input(PointCloud{}, in), std::vector<float>(12, 0.f));
  in.num_points = 0;
  EXPECT_THROW(dsc::pointnetvlad_input(c, in), dsc::Error);
}

TEST(PointNetVladNetwork, OutputShapeAndUnitNorm) {
  dsc::model::PnvNet net(small_config());
  net->reset_parameters(3);
  torch::NoGradGuard no_grad;
  const auto x = torch::rand({5, 256, 3}) * 2 - 1;
  const auto d = net->forward(x);
  ASSERT_EQ(d.sizes().vec(), (std::vector<std::int64_t>{5, 32}));
  for (int b = 0; b < 5; ++b) EXPECT_NEAR(d[b].norm().item<double>(), 1.0, 1e-5);
  // Different scans, different descriptors.
  EXPECT_GT((d[0] - d[1]).norm().item<double>(), 1e-3);
}

TEST(PointNetVladNetwork, TheDefaultHasThePapersShape) {
  const PointNetVladConfig c;
  EXPECT_EQ(c.input.num_points, 4096);
  EXPECT_EQ(c.mlp_widths, (std::vector<int>{64, 64, 64, 128, 1024}));
  EXPECT_EQ(c.netvlad_clusters, 64);
  EXPECT_EQ(c.output_dim, 256);
  PointNetVladConfig shipped = c;
  shipped.mlp_widths.back() = 128;
  dsc::model::PnvNet net(shipped);
  // MLP 3-64-64-64-128-128, NetVLAD 64 x 128 (+ assignment), FC 8192 -> 256.
  const std::int64_t mlp = (3 * 64 + 64) + 2 * (64 * 64 + 64) + (64 * 128 + 128) + (128 * 128 + 128);
  const std::int64_t vlad = 64 * 128 + (128 * 64 + 64);
  EXPECT_EQ(net->num_parameters(), mlp + vlad + 8192 * 256 + 256);
}

TEST(PointNetVladNetwork, InvariantToThePointOrder) {
  const auto m = PointNetVladMethod::random_init(5, small_config());
  const auto x = random_input(256, 7);
  const auto a = m.describe_input(x);
  ASSERT_EQ(a.size(), 32u);
  EXPECT_LT(max_gap(a, m.describe_input(permuted_rows(x, 11))), 1e-5);  // sums in another order: float rounding only
  // A different scan is not the same descriptor.
  EXPECT_GT(max_gap(a, m.describe_input(random_input(256, 8))), 1e-3);
}

TEST(PointNetVladNetwork, BatchedAndSingleDescribeAgree) {
  const auto m = PointNetVladMethod::random_init(5, small_config());
  const auto x = random_input(256, 1), y = random_input(256, 2);
  const auto both = m.describe_inputs({x.data(), y.data()});
  const auto a = m.describe_input(x), b = m.describe_input(y);
  EXPECT_EQ(both[0], a);  // the same forward, row by row
  EXPECT_EQ(both[1], b);
}

// The largest |fast path - LibTorch forward| over every value of the inputs' descriptors.
double fast_torch_gap(const PointNetVladMethod& m, dsc::model::PnvNetImpl& net, const std::vector<std::vector<float>>& inputs) {
  std::vector<const float*> rows;
  for (const auto& x : inputs) rows.push_back(x.data());
  const auto fast = m.describe_inputs(rows);
  const auto ref = dsc::model::torch_describe_inputs(net, rows);
  EXPECT_EQ(fast.size(), inputs.size());
  EXPECT_EQ(ref.size(), inputs.size());
  double gap = 0;
  for (std::size_t b = 0; b < std::min(fast.size(), ref.size()); ++b) gap = std::max(gap, max_gap(fast[b], ref[b]));
  return gap;
}

TEST(PointNetVladFastPath, EqualsTheTorchForwardOnRandomNetworks) {
  PointNetVladConfig tiny;  // odd sizes: 10 points, one layer of 5, 3 clusters, 7 outputs
  tiny.input.num_points = 10;
  tiny.mlp_widths = {5};
  tiny.netvlad_clusters = 3;
  tiny.output_dim = 7;
  PointNetVladConfig shipped_shape;  // 4096 points, 3-64-64-64-128-128, 64 clusters, 256
  shipped_shape.mlp_widths.back() = 128;
  std::uint64_t seed = 21;
  for (const PointNetVladConfig& c : {tiny, small_config(), shipped_shape}) {
    dsc::model::PnvNet net(c);
    net->reset_parameters(++seed);
    const auto m = dsc::model::make_pointnetvlad_method(*net);
    const int n = c.input.num_points;
    const double gap = fast_torch_gap(m, *net, {random_input(n, seed), random_input(n, seed + 100), spiral_input(n)});
    std::printf("random network, %d points, last width %d: max |fast - torch| = %.3g\n", n, c.mlp_widths.back(), gap);
    EXPECT_LT(gap, 1e-5);
    // The method's weights make the same torch network back.
    auto back = dsc::model::pointnetvlad_network(m);
    EXPECT_EQ(fast_torch_gap(m, *back, {random_input(n, seed)}), fast_torch_gap(m, *net, {random_input(n, seed)}));
  }
}

const PointNetVladMethod& shipped() {
  static const PointNetVladMethod m = PointNetVladMethod::load(dsc::test::source_dir() / "models/pointnetvlad.dscm");
  return m;
}

TEST(PointNetVladFastPath, EqualsTheTorchForwardOnTheShippedModel) {
  auto net = dsc::model::pointnetvlad_network(shipped());
  const double hand_made = fast_torch_gap(shipped(), *net, {spiral_input(4096)});
  std::printf("shipped model, spiral input: max |fast - torch| = %.3g\n", hand_made);
  EXPECT_LT(hand_made, 1e-5);
  DSC_REQUIRE_SHARED_DATA();
  const auto real = dsc::pointnetvlad_input(dsc::test::kitti_scan("00", 0), shipped().config().input);
  const double gap = fast_torch_gap(shipped(), *net, {real});
  std::printf("shipped model, KITTI 00/0 prepared: max |fast - torch| = %.3g\n", gap);
  EXPECT_LT(gap, 1e-5);
}

// Golden descriptors of spiral_input: (1) the shipped model's; its constants belong to one model
// file (kGoldenModel: dsc::hex16(dsc::fnv1a(the file's bytes))) and with another file that test
// is skipped, saying so; (2) the random network of seed 2024 in small_config(), whatever the
// shipped model. After replacing models/pointnetvlad.dscm (or deliberately changing the network
// function), print the new constants with
//   build/tests/model/test_pointnetvlad --gtest_also_run_disabled_tests
//       --gtest_filter='PointNetVladGolden.DISABLED_PrintConstants'
// (one command line) and paste its lines over these.
constexpr const char* kGoldenModel = "1907dd468c1530a1";
constexpr float kGoldenShipped[8] = {-0.051501993f, -0.013538749f, -0.0015745763f, 0.017202472f, 0.029291386f, -0.087132744f, 0.045038525f, -0.047985863f};
constexpr double kGoldenShippedSums[2] = {-0.1726171383, -0.4196677925};
constexpr float kGoldenRandom[8] = {-0.2568098f, 0.33402812f, 0.34379545f, 0.016960664f, 0.040407892f, 0.012868766f, -0.37415722f, 0.018849434f};
constexpr double kGoldenRandomSums[2] = {0.7994145295, 0.3133495743};

std::vector<float> shipped_golden_descriptor() { return shipped().describe_input(spiral_input(4096)); }
std::vector<float> random_golden_descriptor() {
  return PointNetVladMethod::random_init(2024, small_config()).describe_input(spiral_input(256));
}
// {sum of the values, sum of (i / size) x value i}.
std::array<double, 2> sums_of(const std::vector<float>& d) {
  std::array<double, 2> s{0, 0};
  for (std::size_t i = 0; i < d.size(); ++i) {
    s[0] += d[i];
    s[1] += double(i) / double(d.size()) * d[i];
  }
  return s;
}
void expect_golden(const std::vector<float>& d, const float (&first)[8], const double (&sums)[2]) {
  ASSERT_GE(d.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_NEAR(d[i], first[i], 1e-5) << "value " << i;
  const auto s = sums_of(d);
  EXPECT_NEAR(s[0], sums[0], 1e-4);
  EXPECT_NEAR(s[1], sums[1], 1e-4);
  double sq = 0;
  for (float v : d) sq += double(v) * v;
  EXPECT_NEAR(sq, 1.0, 1e-5);
}
std::string shipped_model_hash() {
  return dsc::hex16(dsc::fnv1a(dsc::read_file(dsc::test::source_dir() / "models/pointnetvlad.dscm")));
}

TEST(PointNetVladGolden, ShippedModelOnAHandMadeInput) {
  const std::string hash = shipped_model_hash();
  if (hash != kGoldenModel)
    GTEST_SKIP() << "models/pointnetvlad.dscm (FNV-1a " << hash << ") is not the model the golden descriptor was "
                 << "recorded from (" << kGoldenModel << "): regenerate the constants (command in the comment above "
                 << "kGoldenModel, tests/model/test_pointnetvlad.cpp)";
  const auto d = shipped_golden_descriptor();
  ASSERT_EQ(d.size(), 256u);
  expect_golden(d, kGoldenShipped, kGoldenShippedSums);
}

TEST(PointNetVladGolden, RandomNetworkOnAHandMadeInput) {
  const auto d = random_golden_descriptor();
  ASSERT_EQ(d.size(), 32u);
  expect_golden(d, kGoldenRandom, kGoldenRandomSums);
}

TEST(PointNetVladGolden, DISABLED_PrintConstants) {
  std::printf("constexpr const char* kGoldenModel = \"%s\";\n", shipped_model_hash().c_str());
  const auto print = [](const char* name, const std::vector<float>& d) {
    std::printf("constexpr float kGolden%s[8] = {", name);
    for (std::size_t i = 0; i < 8; ++i) std::printf("%s%.8gf", i ? ", " : "", double(d[i]));
    const auto s = sums_of(d);
    std::printf("};\nconstexpr double kGolden%sSums[2] = {%.10g, %.10g};\n", name, s[0], s[1]);
  };
  print("Shipped", shipped_golden_descriptor());
  print("Random", random_golden_descriptor());
}

TEST(PointNetVladFastPath, ShippedModelInvariantToThePointOrder) {
  const auto x = spiral_input(4096);
  const double gap = max_gap(shipped().describe_input(x), shipped().describe_input(permuted_rows(x, 3)));
  EXPECT_LT(gap, 1e-5);  // sums in another order: float rounding only
}

TEST(PointNetVladFastPath, ConcurrentDescribesAgreeWithOneThread) {
  const auto x = spiral_input(4096), y = random_input(4096, 5);
  const auto dx = shipped().describe_input(x), dy = shipped().describe_input(y);
  std::vector<std::vector<float>> got(8);
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < got.size(); ++t)
    pool.emplace_back([&, t] { got[t] = shipped().describe_input(t % 2 ? y : x); });
  for (auto& th : pool) th.join();
  for (std::size_t t = 0; t < got.size(); ++t) EXPECT_EQ(got[t], t % 2 ? dy : dx) << "thread " << t;
}

TEST(PointNetVladModelFile, RoundTripGivesTheSameDescriptorBitForBit) {
  const auto dir = dsc::test::temp_dir("pnv_roundtrip");
  const auto m = PointNetVladMethod::random_init(9, small_config());
  m.save(dir / "m.dscm");
  const auto l = PointNetVladMethod::load(dir / "m.dscm");
  EXPECT_EQ(l.config().mlp_widths, small_config().mlp_widths);
  EXPECT_EQ(l.config().input.num_points, 256);
  const PointCloud c = ground_and_wall(3000);
  EXPECT_EQ(m.describe(c).values, l.describe(c).values);
  l.save(dir / "again.dscm");
  EXPECT_EQ(dsc::read_file(dir / "m.dscm"), dsc::read_file(dir / "again.dscm"));
  std::filesystem::remove_all(dir);
}

void expect_error_naming(const std::filesystem::path& path, const std::string& what) {
  try {
    PointNetVladMethod::load(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(PointNetVladModelFile, CorruptTruncatedAndForeignFilesNameTheFile) {
  const auto dir = dsc::test::temp_dir("pnv_corrupt");
  const auto m = PointNetVladMethod::random_init(9, small_config());
  m.save(dir / "m.dscm");
  const std::string bytes = dsc::read_file(dir / "m.dscm");
  std::string flipped = bytes;
  flipped[flipped.size() - 100] ^= 0x40;  // a weight
  dsc::write_file_atomic(dir / "flipped.dscm", flipped);
  expect_error_naming(dir / "flipped.dscm", "checksum");
  dsc::write_file_atomic(dir / "short.dscm", bytes.substr(0, bytes.size() / 2));
  expect_error_naming(dir / "short.dscm", "truncated");
  std::string dsc_magic = bytes;
  std::memcpy(dsc_magic.data(), "DSCMODEL", 8);  // a DSC model file's magic
  dsc::write_file_atomic(dir / "dsc.dscm", dsc_magic);
  expect_error_naming(dir / "dsc.dscm", "not a PointNetVLAD model file");
  expect_error_naming(dir / "missing.dscm", "");
  std::filesystem::remove_all(dir);
}

TEST(PointNetVladModelFile, TensorsThatDoNotFitTheConfigurationNameTheFile) {
  const auto dir = dsc::test::temp_dir("pnv_shapes");
  const auto m = PointNetVladMethod::random_init(9, small_config());
  const auto& tensors = dsc::model::pointnetvlad_tensors(m);  // 2 x 2 MLP + 3 NetVLAD + 2 FC
  PointNetVladConfig other = small_config();
  other.mlp_widths = {16, 31};
  dsc::write_file_atomic(dir / "shape.dscm", dsc::model::encode_pointnetvlad(other, tensors));
  expect_error_naming(dir / "shape.dscm", "tensor 'mlp1.weight' has the wrong shape");
  other.mlp_widths = {16, 32, 32};
  dsc::write_file_atomic(dir / "count.dscm", dsc::model::encode_pointnetvlad(other, tensors));
  expect_error_naming(dir / "count.dscm", "model has 9 tensors, its configuration implies 11");
  auto renamed = tensors;
  renamed[0].name = "mlp9.weight";
  dsc::write_file_atomic(dir / "name.dscm", dsc::model::encode_pointnetvlad(small_config(), renamed));
  expect_error_naming(dir / "name.dscm", "unexpected tensor 'mlp9.weight'");
  std::filesystem::remove_all(dir);
}

TEST(PointNetVladMethodRegistry, MakesTheMethodAndNamesAMissingModel) {
  dsc::MethodOptions o;
  o.random_init_seed = 3;
  const auto m = dsc::make_method("pointnetvlad", o);
  EXPECT_EQ(m->name(), "pointnetvlad");
  const auto d = m->describe(ground_and_wall(5000));
  EXPECT_EQ(d.rows, 1u);
  EXPECT_EQ(d.cols, 256u);
  EXPECT_EQ(d.key, d.values);
  EXPECT_EQ(m->similarity(d, d), 0.0);
  dsc::MethodOptions missing;
  missing.pointnetvlad_model = "/nonexistent/pnv.dscm";
  try {
    dsc::make_method("pointnetvlad", missing);
    ADD_FAILURE() << "no error";
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/pnv.dscm"), std::string::npos) << e.what();
  }
  // Named explicitly, never by "all".
  const auto all = dsc::parse_method_list("all");
  EXPECT_EQ(std::count(all.begin(), all.end(), "pointnetvlad"), 0);
}

TEST(PointNetVladAugment, YawKeepsRangesAndOcclusionEmptiesTheSector) {
  auto x = random_input(512, 4);
  const auto before = x;
  dsc::train::AugmentConfig yaw_only;
  yaw_only.occlusion_probability = 0;
  const auto p = dsc::train::augment_points(x, yaw_only, 77);
  EXPECT_NE(p.yaw, 0.0);
  for (std::size_t i = 0; i < x.size(); i += 3) {
    EXPECT_NEAR(std::hypot(x[i], x[i + 1]), std::hypot(before[i], before[i + 1]), 1e-5);
    EXPECT_EQ(x[i + 2], before[i + 2]);
  }
  dsc::train::AugmentConfig occlude;
  occlude.yaw_probability = 0;
  occlude.occlusion_probability = 1;
  auto y = before;
  const auto q = dsc::train::augment_points(y, occlude, 78);
  ASSERT_TRUE(q.occluded);
  EXPECT_GT(q.dropped, 0);
  EXPECT_EQ(y.size(), before.size());
  const double kPi = 3.14159265358979323846, width = 30 * kPi / 180;
  for (std::size_t i = 0; i < y.size(); i += 3) {
    double a = std::atan2(y[i + 1], y[i]) - q.occlusion_start;
    a -= 2 * kPi * std::floor(a / (2 * kPi));
    EXPECT_GE(a, width);
  }
  auto z = before;
  dsc::train::augment_points(z, occlude, 78);
  EXPECT_EQ(z, y);  // a function of the seed
}

TEST(PointNetVladValidation, SameScanPairsScoreAboveOthersOnAnyNumberOfThreads) {
  // Frames 0 and 2 are the same scan, 1 and 3 two others: the positive (2, 0) scores 0, above
  // every negative, so F1max is 1 however many threads describe the frames.
  dsc::train::PointValidationSet v;
  v.seq.num_points = 256;
  for (const auto& x : {random_input(256, 1), random_input(256, 2), random_input(256, 1), random_input(256, 3)}) {
    v.seq.points.insert(v.seq.points.end(), x.begin(), x.end());
    v.seq.positions.push_back({0.0, 0.0});
    v.seq.times.push_back(double(v.seq.times.size()));
  }
  v.pairs = {{2, 0, 1}, {1, 0, 0}, {3, 0, 0}, {3, 1, 0}, {3, 2, 0}};
  const auto m = PointNetVladMethod::random_init(5, small_config());
  for (int threads : {1, 2, 3}) {
    dsc::set_num_threads(threads);
    const auto r = dsc::train::validate(m, v);
    EXPECT_EQ(r.f1_max, 1.0) << threads << " threads";
    EXPECT_EQ(r.f1_threshold, 0.0) << threads << " threads";
  }
  dsc::set_num_threads(1);
}

TEST(PointCache, RoundTripAndKeyMismatch) {
  const auto dir = dsc::test::temp_dir("pnv_cache");
  dsc::train::SequencePoints s;
  s.name = "seq";
  s.num_points = 4;
  s.points = random_input(8, 1);  // 2 frames of 4 points
  s.positions = {{1.0, 2.0}, {3.0, 4.0}};
  s.times = {0.0, 0.1};
  dsc::train::save_points(dir / "p.dscp", s, "key");
  const auto l = dsc::train::load_points(dir / "p.dscp", "key");
  EXPECT_EQ(l.points, s.points);
  EXPECT_EQ(l.times, s.times);
  EXPECT_EQ(l.positions[1], s.positions[1]);
  EXPECT_EQ(l.name, "seq");
  EXPECT_THROW(dsc::train::load_points(dir / "p.dscp", "other"), dsc::Error);
  const std::string bytes = dsc::read_file(dir / "p.dscp");
  dsc::write_file_atomic(dir / "short.dscp", bytes.substr(0, bytes.size() - 5));
  try {
    dsc::train::load_points(dir / "short.dscp");
    ADD_FAILURE() << "no error";
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.dscp"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
