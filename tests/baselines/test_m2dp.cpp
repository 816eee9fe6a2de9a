// M2DP: shape, normalisation, determinism, rotation/translation invariance, real-scan ranking.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"
#include "test_util.hpp"

namespace dsc {
namespace {

using test::kitti_scan;
using test::rotated_z;

double norm(const std::vector<float>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += double(v[i]) * v[i];
  return std::sqrt(s);
}

// A small real-looking scene without shared data: a ground plane, a wall, a pole; asymmetric.
PointCloud scene() {
  PointCloud c;
  for (int i = -30; i <= 30; ++i)
    for (int j = -20; j <= 20; ++j) c.points.push_back({0.5f * float(i), 0.5f * float(j), -1.7f, 0.f});
  for (int i = 0; i < 40; ++i)
    for (int k = 0; k < 10; ++k) c.points.push_back({8.f, -5.f + 0.3f * float(i), -1.7f + 0.3f * float(k), 0.f});
  for (int k = 0; k < 30; ++k) c.points.push_back({-3.f, 6.f, -1.7f + 0.2f * float(k), 0.f});
  return c;
}

TEST(M2dp, ShapeNormsAndSign) {
  const M2dp m;
  const Descriptor d = m.describe(scene());
  ASSERT_EQ(d.rows, 1u);
  ASSERT_EQ(d.cols, 192u);
  ASSERT_EQ(d.values.size(), 192u);
  EXPECT_EQ(d.key, d.values);
  EXPECT_TRUE(d.aux.empty());
  EXPECT_NEAR(norm(d.values, 0, 64), 1.0, 1e-5);     // first left singular vector
  EXPECT_NEAR(norm(d.values, 64, 192), 1.0, 1e-5);   // first right singular vector
  for (float v : d.values) EXPECT_GE(v, -1e-6f);     // A >= 0: one-signed, oriented positive
  EXPECT_TRUE(m.retrieval().key_is_final);
  EXPECT_EQ(m.describe(scene()).values, d.values);   // deterministic
  EXPECT_NEAR(m.similarity(d, d), 0.0, 1e-12);
}

TEST(M2dp, InvariantToRotationAndTranslation) {
  const M2dp m;
  const PointCloud s = scene();
  const Descriptor d = m.describe(s);
  for (double yaw : {17.0, 90.0, 180.0, -123.0}) {
    EXPECT_LT(-m.similarity(d, m.describe(rotated_z(s, yaw))), 0.02) << yaw;
  }
  PointCloud moved = s;
  for (auto& p : moved.points) p.x += 3.f, p.y -= 2.f, p.z += 1.f;
  EXPECT_LT(-m.similarity(d, m.describe(moved)), 0.02);
}

TEST(M2dp, RealScans) {
  DSC_REQUIRE_SHARED_DATA();
  const M2dp m;
  const PointCloud f0 = kitti_scan("00", 0);
  const Descriptor d0 = m.describe(f0);
  EXPECT_LT(-m.similarity(d0, m.describe(rotated_z(f0, 37.0))), 0.01);
  const double near = -m.similarity(d0, m.describe(kitti_scan("00", 1)));
  for (int f : {94, 198}) EXPECT_LT(near, -m.similarity(d0, m.describe(kitti_scan("00", f)))) << f;
}

TEST(M2dp, DegenerateClouds) {
  const M2dp m;
  const Descriptor e = m.describe(PointCloud{});
  ASSERT_EQ(e.values.size(), 192u);
  for (float v : e.values) EXPECT_EQ(v, 0.f);
  PointCloud one;
  one.points.push_back({1.f, 2.f, 3.f, 0.f});
  one.points.push_back({std::nanf(""), 2.f, 3.f, 0.f});  // non-finite points are ignored
  const Descriptor d1 = m.describe(one);
  for (float v : d1.values) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(norm(d1.values, 0, 192), std::sqrt(2.0), 1e-5);
  Descriptor wrong = d1;
  wrong.values.pop_back();
  EXPECT_THROW(m.similarity(d1, wrong), Error);
}

TEST(Baselines, DescribeIsThreadSafe) {
  const PointCloud s = scene();
  for (const char* name : {"sc", "isc", "m2dp", "iris"}) {
    const auto m = make_baseline(name);
    const Descriptor ref = m->describe(s);
    Descriptor other;
    std::thread t([&] { other = m->describe(s); });
    const Descriptor mine = m->describe(s);
    t.join();
    EXPECT_EQ(other.values, ref.values) << name;
    EXPECT_EQ(mine.values, ref.values) << name;
    EXPECT_EQ(other.aux, ref.aux) << name;
  }
}

TEST(Baselines, FactoryByName) {
  for (const char* name : {"sc", "isc", "m2dp", "iris"}) EXPECT_EQ(make_baseline(name)->name(), name);
  EXPECT_THROW(make_baseline("nope"), Error);
}

}  // namespace
}  // namespace dsc
