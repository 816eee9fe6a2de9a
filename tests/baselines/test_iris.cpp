// LiDAR-Iris: code image bits, self distance, shift recovery, real-scan ranking, edge cases.
#include <gtest/gtest.h>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"
#include "test_util.hpp"

namespace dsc {
namespace {

using test::kitti_scan;
using test::rotated_z;

TEST(LidarIris, CodeImageBits) {
  const LidarIris iris;
  PointCloud c;
  c.points.push_back({10.5f, 0.f, -2.5f, 0.f});   // row 10, col 0, layer 0
  c.points.push_back({10.5f, 0.f, 0.2f, 0.f});    // same pixel, layer 3
  c.points.push_back({0.f, 20.2f, 9.f, 0.f});     // row 20, col 90, above the top: layer 7
  c.points.push_back({-5.5f, 0.01f, -7.f, 0.f});  // row 5, col 179, below: layer 0
  c.points.push_back({80.f, 0.f, 0.f, 0.f});      // at max_radius: dropped
  c.points.push_back({std::nanf(""), 0.f, 0.f, 0.f});  // non-finite: dropped
  c.points.push_back({10.5f, 0.f, std::nanf(""), 0.f});  // NaN height: layer 0 of (10, 0)
  const auto img = iris.code_image(c);
  ASSERT_EQ(img.size(), 80u * 360u);
  EXPECT_EQ(img[10 * 360 + 0], 0b1001);
  EXPECT_EQ(img[20 * 360 + 90], 0b10000000);
  EXPECT_EQ(img[5 * 360 + 179], 0b1);
  int set = 0;
  for (auto v : img) set += v != 0;
  EXPECT_EQ(set, 3);
  const Descriptor d = iris.describe(c);
  EXPECT_EQ(d.rows, 360u);
  EXPECT_EQ(d.cols, 40u);  // 2 x ceil(80 * 4 / 16)
  EXPECT_EQ(d.aux.size(), 360u * 20u + 360u);
  EXPECT_EQ(d.key.size(), 80u);
  EXPECT_FLOAT_EQ(d.key[10], 2.f / (360 * 8));
  for (float v : d.values) EXPECT_TRUE(v >= 0.f && v <= 65535.f && v == std::floor(v));
}

TEST(LidarIris, SelfDistanceZeroAndShiftRecovery) {
  DSC_REQUIRE_SHARED_DATA();
  const LidarIris iris;
  const PointCloud f0 = kitti_scan("00", 0);
  const Descriptor d0 = iris.describe(f0);
  EXPECT_EQ(iris.distance(d0, d0).first, 0.0);
  EXPECT_EQ(iris.distance(d0, d0).second, 0);
  for (int deg : {37, 180, -100}) {
    const Descriptor dr = iris.describe(rotated_z(f0, deg));
    const auto [dist, shift] = iris.distance(dr, d0);
    EXPECT_LT(dist, 0.01) << deg;
    EXPECT_EQ(shift, (deg + 360) % 360) << deg;
    EXPECT_NEAR(*iris.relative_yaw(dr, d0), deg * M_PI / 180, 1e-9) << deg;
  }
  // The full search agrees on these and is never worse in general.
  LidarIrisConfig cfg;
  cfg.full_search = true;
  const LidarIris full(cfg);
  const Descriptor d1 = iris.describe(kitti_scan("00", 1)), d94 = iris.describe(kitti_scan("00", 94));
  EXPECT_LE(full.distance(d0, d94).first, iris.distance(d0, d94).first);
  EXPECT_EQ(full.distance(d0, d1), iris.distance(d0, d1));
}

TEST(LidarIris, RealScansRankRevisitsAboveNegatives) {
  DSC_REQUIRE_SHARED_DATA();
  const LidarIris iris;
  const Descriptor q = iris.describe(kitti_scan("08", 720));
  const double revisit = iris.similarity(q, iris.describe(kitti_scan("08", 1500)));
  for (int f : {0, 5, 15, 94, 95, 198})
    EXPECT_GT(revisit, iris.similarity(q, iris.describe(kitti_scan("00", f)))) << f;
  const Descriptor d0 = iris.describe(kitti_scan("00", 0));
  const double near = iris.similarity(d0, iris.describe(kitti_scan("00", 1)));
  for (int f : {94, 198}) EXPECT_GT(near, iris.similarity(d0, iris.describe(kitti_scan("00", f)))) << f;
}

TEST(LidarIris, EmptyCloudAndForeignDescriptors) {
  const LidarIris iris;
  const Descriptor e = iris.describe(PointCloud{});
  EXPECT_EQ(iris.distance(e, e).first, 1.0);
  EXPECT_EQ(iris.similarity(e, e), -1.0);
  EXPECT_THROW(iris.similarity(e, ScanContext().describe(PointCloud{})), Error);
  LidarIrisConfig bad;
  bad.num_layers = 9;
  EXPECT_THROW(LidarIris{bad}, Error);
}

}  // namespace
}  // namespace dsc
