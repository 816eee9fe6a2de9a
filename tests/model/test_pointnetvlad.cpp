// Tests of the PointNetVLAD baseline: input preparation on hand-made clouds, the network's
// output, invariance to the point order, model file round trips and failures, the registry, the
// point augmentation and the point cache.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/pointnetvlad.hpp"
#include "dsc/train.hpp"
#include "pointnetvlad_net.hpp"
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
  std::vector<std::size_t> perm(256);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::mt19937_64 g(11);
  std::shuffle(perm.begin(), perm.end(), g);
  std::vector<float> y(x.size());
  for (std::size_t i = 0; i < 256; ++i)
    for (std::size_t k = 0; k < 3; ++k) y[3 * i + k] = x[3 * perm[i] + k];
  const auto a = m.describe_input(x), b = m.describe_input(y);
  ASSERT_EQ(a.size(), 32u);
  double diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff = std::max(diff, double(std::abs(a[i] - b[i])));
  EXPECT_LT(diff, 1e-5);  // sums in another order: float rounding only
  // A different scan is not the same descriptor.
  const auto c = m.describe_input(random_input(256, 8));
  double other = 0;
  for (std::size_t i = 0; i < a.size(); ++i) other = std::max(other, double(std::abs(a[i] - c[i])));
  EXPECT_GT(other, 1e-3);
}

TEST(PointNetVladNetwork, BatchedAndSingleDescribeAgree) {
  const auto m = PointNetVladMethod::random_init(5, small_config());
  const auto x = random_input(256, 1), y = random_input(256, 2);
  const auto both = m.describe_inputs({x.data(), y.data()});
  const auto a = m.describe_input(x), b = m.describe_input(y);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(both[0][i], a[i], 1e-6);
    EXPECT_NEAR(both[1][i], b[i], 1e-6);
  }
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
