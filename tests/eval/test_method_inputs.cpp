// Every method given extreme, non-finite or degenerate points either describes them (a
// descriptor of its own shape with finite values, whose similarity to itself is finite) or
// refuses the scan with dsc::Error (BadInput). Nothing crashes (the CI also runs this under the
// sanitizers of the fuzz build). The scans are those a broken driver, a bad PCD or a hand-made
// file can hand the library: readers drop NaN points, a library caller may not. Every scan is
// labelled (labels cycling over road, building, pole, vegetation, fence, traffic-sign; methods
// without semantics ignore them), so the semantic method meets the same points.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dsc/error.hpp"
#include "dsc/eval/methods.hpp"
#include "dsc/semantic.hpp"

namespace {

using dsc::Point;
using dsc::PointCloud;

constexpr float kMax = std::numeric_limits<float>::max();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kDenorm = std::numeric_limits<float>::denorm_min();

// A plausible street scene (ground, two walls, poles) to which the extreme points are added.
PointCloud street(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-40.f, 40.f), h(0.f, 4.f);
  PointCloud c;
  for (int i = 0; i < 3000; ++i) c.points.push_back({u(rng), u(rng), -1.7f, 0.3f});
  for (int i = 0; i < 1500; ++i) c.points.push_back({u(rng), 8.f, h(rng) - 1.7f, 0.5f});
  for (int i = 0; i < 1500; ++i) c.points.push_back({u(rng), -9.f, h(rng) - 1.7f, 0.5f});
  for (int k = 0; k < 10; ++k)
    for (int i = 0; i < 50; ++i) c.points.push_back({4.f * float(k) - 20.f, 5.f, 0.1f * float(i) - 1.7f, 0.9f});
  return c;
}

PointCloud with(PointCloud c, std::vector<Point> extra) {
  c.points.insert(c.points.end(), extra.begin(), extra.end());
  return c;
}

PointCloud repeat(Point p, int n) {
  PointCloud c;
  c.points.assign(static_cast<std::size_t>(n), p);
  return c;
}

std::vector<std::pair<std::string, PointCloud>> adversarial_scans() {
  std::vector<std::pair<std::string, PointCloud>> s;
  const PointCloud base = street(7);
  s.push_back({"empty", PointCloud{}});
  s.push_back({"one point", repeat({3.f, 4.f, 0.f, 0.f}, 1)});
  s.push_back({"one point at the origin", repeat({0.f, 0.f, 0.f, 0.f}, 1)});
  s.push_back({"5000 copies of one point", repeat({5.f, -2.f, 1.f, 0.4f}, 5000)});
  s.push_back({"5000 points at the origin", repeat({0.f, 0.f, 0.f, 0.f}, 5000)});
  s.push_back({"only NaN points", repeat({kNaN, kNaN, kNaN, kNaN}, 100)});
  s.push_back({"only infinite points", repeat({kInf, -kInf, kInf, 0.f}, 100)});
  s.push_back({"street + NaN and inf points", with(base, {{kNaN, 1.f, 1.f, 0.f}, {1.f, kInf, 0.f, 0.f}, {0.f, 0.f, -kInf, 0.f}})});
  s.push_back({"street + NaN and inf intensity", with(base, {{1.f, 2.f, 0.f, kNaN}, {2.f, 1.f, 0.f, kInf}, {3.f, 1.f, 0.f, -kMax}})});
  s.push_back({"street + one point at 3e19 m", with(base, {{3e19f, 0.f, 0.f, 0.f}})});
  s.push_back({"street + one point at FLT_MAX", with(base, {{kMax, kMax, kMax, 0.f}})});
  s.push_back({"street + points at +-FLT_MAX", with(base, {{kMax, -kMax, kMax, 0.f}, {-kMax, kMax, -kMax, 0.f}})});
  s.push_back({"street scaled to 1e30 m", [&] {
                 PointCloud c = base;
                 for (auto& p : c.points) p = {p.x * 1e28f, p.y * 1e28f, p.z * 1e28f, p.intensity};
                 return c;
               }()});
  s.push_back({"street scaled to denormals", [&] {
                 PointCloud c = base;
                 for (auto& p : c.points) p = {p.x * 1e-40f, p.y * 1e-40f, p.z * 1e-40f, p.intensity};
                 return c;
               }()});
  s.push_back({"denormal points", with(repeat({kDenorm, -kDenorm, kDenorm, 0.f}, 200), {{-kDenorm, kDenorm, 0.f, 0.f}})});
  s.push_back({"a vertical line", [] {
                 PointCloud c;
                 for (int i = 0; i < 2000; ++i) c.points.push_back({2.f, 3.f, 0.01f * float(i), 0.f});
                 return c;
               }()});
  s.push_back({"a horizontal line", [] {
                 PointCloud c;
                 for (int i = 0; i < 2000; ++i) c.points.push_back({0.02f * float(i) - 20.f, 1.f, -1.7f, 0.f});
                 return c;
               }()});
  s.push_back({"a flat disc", [] {
                 PointCloud c;
                 for (int i = 0; i < 4000; ++i) {
                   const float a = 0.01f * float(i), r = 0.01f * float(i % 500);
                   c.points.push_back({r * std::cos(a), r * std::sin(a), 0.f, 0.f});
                 }
                 return c;
               }()});
  s.push_back({"all points beyond every range", repeat({1e6f, 1e6f, 0.f, 0.f}, 300)});
  s.push_back({"street + 1e5 points in one cell", with(base, repeat({10.f, 10.f, 0.f, 1.f}, 100000).points)});
  return s;
}

PointCloud labelled(PointCloud c) {
  namespace sem = dsc::semantic;
  const std::uint16_t classes[] = {sem::kRoad, sem::kBuilding, sem::kPole, sem::kVegetation, sem::kFence,
                                   sem::kTrafficSign};
  c.labels.resize(c.points.size());
  for (std::size_t i = 0; i < c.labels.size(); ++i) c.labels[i] = classes[i % 6];
  return c;
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

std::vector<std::string> methods() {
  std::vector<std::string> names = dsc::eval::available_methods();
  return names;
}

TEST(MethodInputs, EveryMethodDescribesOrRefusesAdversarialScans) {
  const auto scans = adversarial_scans();
  dsc::eval::MethodOptions options;
#ifdef DSC_EVAL_HAVE_TORCH
  options.random_init_seed = 5;  // DSC: the network's arithmetic, not its training, is under test
#endif  // without LibTorch (no random weights): the shipped model
  std::size_t described = 0, refused = 0;
  const auto names = methods();
  ASSERT_GE(names.size(), 4u);
  for (const auto& name : names) {
    const dsc::MethodPtr m = dsc::eval::make_method(name, options);
    const dsc::Descriptor reference = m->describe(labelled(street(7)));
    ASSERT_FALSE(reference.empty()) << name;
    for (const auto& [what, raw] : scans) {
      SCOPED_TRACE(name + ": " + what);
      const PointCloud cloud = labelled(raw);
      dsc::Descriptor d;
      try {
        d = m->describe(cloud);
      } catch (const dsc::Error& e) {
        EXPECT_EQ(e.kind(), dsc::Error::Kind::BadInput) << e.what();
        EXPECT_GT(std::string(e.what()).size(), 10u);
        ++refused;
        continue;
      }
      ++described;
      EXPECT_EQ(d.rows, reference.rows);
      EXPECT_EQ(d.cols, reference.cols);
      EXPECT_EQ(d.values.size(), reference.values.size());
      EXPECT_EQ(d.key.size(), reference.key.size());
      EXPECT_TRUE(all_finite(d.values));
      EXPECT_TRUE(all_finite(d.key));
      const double self = m->similarity(d, d), cross = m->similarity(d, reference);
      EXPECT_TRUE(std::isfinite(self)) << self;
      EXPECT_FALSE(std::isnan(cross));
    }
  }
  EXPECT_EQ(described + refused, names.size() * scans.size());
  EXPECT_GT(described, 0u);
}

// The M2DP descriptor is scale-invariant; its guard against overflow (a cloud of extent beyond
// 2^40 m is scaled by a power of two) keeps that exactly.
TEST(MethodInputs, M2dpOfAHugeCloudIsTheDescriptorOfTheCloud) {
  const dsc::MethodPtr m = dsc::eval::make_method("m2dp");
  const PointCloud base = street(11);
  PointCloud big = base;
  for (auto& p : big.points) p = {p.x * 0x1p80f, p.y * 0x1p80f, p.z * 0x1p80f, p.intensity};
  const dsc::Descriptor a = m->describe(base), b = m->describe(big);
  ASSERT_EQ(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < a.values.size(); ++i) EXPECT_NEAR(a.values[i], b.values[i], 1e-5) << i;
}

}  // namespace
