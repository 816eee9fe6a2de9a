// Scan Context: the reference's distances and shifts on real KITTI scans, invariances, edge cases.
#include <gtest/gtest.h>

#include <limits>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"
#include "polar.hpp"
#include "test_util.hpp"

namespace dsc {
namespace {

using test::kitti_scan;
using test::rotated_z;

using test::bin_centre_cloud;

TEST(ScanContext, FastAzimuthIsAccurate) {
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double a = 2 * M_PI * i / 200000.0;
    const float x = float(std::cos(a) * 7.3), y = float(std::sin(a) * 7.3);
    double ref = std::atan2(double(y), double(x));
    if (ref < 0) ref += 2 * M_PI;
    double err = std::fabs(baselines_detail::fast_azimuth(x, y) - ref);
    err = std::min(err, 2 * M_PI - err);
    worst = std::max(worst, err);
  }
  EXPECT_LT(worst, 2e-5);
  EXPECT_EQ(baselines_detail::fast_azimuth(0.f, 0.f), 0.f);
}

TEST(ScanContext, FastBinningEqualsReferenceFormulas) {
  DSC_REQUIRE_SHARED_DATA();
  const PointCloud cloud = kitti_scan("00", 0);
  const baselines_detail::PolarGrid grid(20, 60, 80.0);
  std::vector<int> fast;
  grid.for_each(cloud, [&](int bin, const Point& p) { fast.push_back(bin), (void)p; });
  std::vector<int> exact;
  for (const auto& p : cloud.points) {
    const int b = grid.exact_bin(p.x, p.y);
    if (b >= 0) exact.push_back(b);
  }
  EXPECT_EQ(fast, exact);
  EXPECT_GT(exact.size(), 100000u);
}

struct RefRow {
  const char* seq_a;
  int a;
  const char* seq_b;
  int b;
  double distance;
  int shift;
};

// notes/scan-context-reference.md: the reference implementation's distances and shifts.
TEST(ScanContext, ReproducesReferenceTable) {
  DSC_REQUIRE_SHARED_DATA();
  const ScanContext sc;
  const RefRow rows[] = {
      {"00", 0, "00", 1, 0.0995, 0},    {"00", 0, "00", 5, 0.2684, 0},
      {"00", 0, "00", 15, 0.4406, 0},   {"00", 94, "00", 95, 0.0974, 0},
      {"00", 198, "00", 199, 0.1277, 0}, {"00", 0, "00", 94, 0.5003, 32},
      {"00", 0, "00", 198, 0.5751, 35}, {"00", 94, "00", 198, 0.6100, 19},
      {"00", 15, "00", 94, 0.4001, 0},  {"08", 720, "08", 1500, 0.2198, 35},
  };
  for (const auto& r : rows) {
    const auto [dist, shift] = sc.distance(sc.describe(kitti_scan(r.seq_a, r.a)),
                                           sc.describe(kitti_scan(r.seq_b, r.b)));
    EXPECT_NEAR(dist, r.distance, 0.005) << r.seq_a << "/" << r.a << " - " << r.b;
    EXPECT_EQ(shift, r.shift) << r.seq_a << "/" << r.a << " - " << r.b;
  }
}

TEST(ScanContext, ReferenceNegativesAndPerturbations) {
  DSC_REQUIRE_SHARED_DATA();
  const ScanContext sc;
  const Descriptor q = sc.describe(kitti_scan("08", 720));
  double min_d = 1e9;
  int argmin = -1;
  for (int f : {0, 1, 2, 3, 4, 5, 15, 94, 95, 198, 199}) {
    const double d = sc.distance(q, sc.describe(kitti_scan("00", f))).first;
    EXPECT_GE(d, 0.3561 - 0.005) << f;
    EXPECT_LE(d, 0.510 + 0.005) << f;
    if (d < min_d) min_d = d, argmin = f;
  }
  EXPECT_NEAR(min_d, 0.3561, 0.005);
  EXPECT_EQ(argmin, 95);

  const PointCloud f0 = kitti_scan("00", 0);
  const Descriptor d0 = sc.describe(f0);
  auto r37 = sc.distance(sc.describe(rotated_z(f0, 37.0)), d0);
  EXPECT_NEAR(r37.first, 0.0445, 0.005);
  EXPECT_EQ(r37.second, 6);
  EXPECT_NEAR(*sc.relative_yaw(sc.describe(rotated_z(f0, 37.0)), d0), 36.0 * M_PI / 180, 1e-9);
  auto r180 = sc.distance(sc.describe(rotated_z(f0, 180.0)), d0);
  EXPECT_NEAR(r180.first, 0.0, 0.005);
  EXPECT_EQ(r180.second, 30);
  auto occ = sc.distance(d0, sc.describe(test::without_azimuths(kitti_scan("00", 1), 0.0, 30.0)));
  EXPECT_NEAR(occ.first, 0.1004, 0.005);
  EXPECT_EQ(occ.second, 0);
}

TEST(ScanContext, SelfDistanceIsZero) {
  const ScanContext sc;
  const Descriptor d = sc.describe(bin_centre_cloud(1));
  EXPECT_NEAR(sc.distance(d, d).first, 0.0, 1e-12);
  EXPECT_EQ(sc.distance(d, d).second, 0);
  EXPECT_NEAR(sc.similarity(d, d), 0.0, 1e-12);
}

TEST(ScanContext, InvariantToYawOfWholeSectors) {
  const ScanContext sc;
  const PointCloud a = bin_centre_cloud(2);
  const Descriptor da = sc.describe(a), db = sc.describe(bin_centre_cloud(3));
  const auto ab = sc.distance(da, db);
  for (int k : {1, 7, 23, 30, 59}) {
    const Descriptor dr = sc.describe(rotated_z(a, 6.0 * k));
    const auto self = sc.distance(dr, da);
    EXPECT_LT(self.first, 1e-6) << k;
    EXPECT_EQ(self.second, k);
    EXPECT_NEAR(*sc.relative_yaw(dr, da), baselines_detail::shift_to_yaw(k, 60), 1e-12);
    const auto rb = sc.distance(dr, db);
    EXPECT_NEAR(rb.first, ab.first, 1e-6) << k;
    EXPECT_EQ(rb.second, (ab.second + k) % 60) << k;
  }
}

TEST(ScanContext, RealScanQuarterTurnsAreExact) {
  DSC_REQUIRE_SHARED_DATA();
  const ScanContext sc;
  const PointCloud a = kitti_scan("00", 0);
  const Descriptor da = sc.describe(a), db = sc.describe(kitti_scan("00", 5));
  const double ab = sc.distance(da, db).first;
  for (int q : {1, 2, 3}) {
    PointCloud r = a;  // exact quarter turns: (x, y) -> (-y, x)
    for (int i = 0; i < q; ++i)
      for (auto& p : r.points) p = {-p.y, p.x, p.z, p.intensity};
    const Descriptor dr = sc.describe(r);
    EXPECT_LT(sc.distance(dr, da).first, 1e-6);
    EXPECT_EQ(sc.distance(dr, da).second, 15 * q);
    EXPECT_NEAR(sc.distance(dr, db).first, ab, 1e-6);
  }
}

TEST(ScanContext, DescriptorLayoutAndBinRules) {
  const ScanContext sc;
  PointCloud c;
  c.points.push_back({1.f, 1.f, 0.5f, 0.f});     // ring 0, azimuth 45 -> sector 7
  c.points.push_back({1.f, 1.f, -0.5f, 0.f});    // same bin, lower: max keeps 2.5
  c.points.push_back({-10.f, 0.f, -3.f, 0.f});   // range 10 -> ring 2; 180 deg -> sector 29; z + 2 = -1
  c.points.push_back({0.f, -80.f, 1.f, 0.f});    // range 80 kept in the last ring; 270 deg -> sector 44
  c.points.push_back({80.1f, 0.f, 1.f, 0.f});    // beyond max radius: dropped
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.points.push_back({nan, 1.f, 1.f, 0.f});      // non-finite: dropped
  c.points.push_back({5.f, 5.f, nan, 0.f});      // NaN height: never the max
  const Descriptor d = sc.describe(c);
  ASSERT_EQ(d.rows, 20u);
  ASSERT_EQ(d.cols, 60u);
  ASSERT_EQ(d.values.size(), 1200u);
  EXPECT_FLOAT_EQ(d.values[0 * 60 + 7], 2.5f);
  EXPECT_FLOAT_EQ(d.values[2 * 60 + 29], -1.0f);
  EXPECT_FLOAT_EQ(d.values[19 * 60 + 44], 3.0f);
  int nonzero = 0;
  for (float v : d.values) nonzero += v != 0.f;
  EXPECT_EQ(nonzero, 3);
  ASSERT_EQ(d.key.size(), 20u);
  EXPECT_FLOAT_EQ(d.key[0], 2.5f / 60);
  ASSERT_EQ(d.aux.size(), 120u);
  EXPECT_FLOAT_EQ(d.aux[7], 2.5f / 20);     // sector key
  EXPECT_FLOAT_EQ(d.aux[60 + 29], 1.0f);    // column norm
  const auto t = sc.retrieval();
  EXPECT_FALSE(t.key_is_final);
  EXPECT_EQ(t.candidates, 10);
}

TEST(ScanContext, EmptyCloudGivesZeroImageThatMatchesNothing) {
  const ScanContext sc;
  const Descriptor e = sc.describe(PointCloud{});
  ASSERT_EQ(e.values.size(), 1200u);
  for (float v : e.values) EXPECT_EQ(v, 0.f);
  const Descriptor d = sc.describe(bin_centre_cloud(4));
  EXPECT_EQ(sc.distance(e, d).first, 1.0);
  EXPECT_EQ(sc.distance(e, e).first, 1.0);
  EXPECT_EQ(sc.similarity(d, e), -1.0);
}

TEST(ScanContext, FullSearchIsNeverWorse) {
  ScanContextConfig cfg;
  cfg.full_search = true;
  const ScanContext full(cfg), fast;
  for (unsigned s = 10; s < 15; ++s) {
    const Descriptor a = fast.describe(bin_centre_cloud(s)), b = fast.describe(bin_centre_cloud(s + 100));
    EXPECT_LE(full.distance(a, b).first, fast.distance(a, b).first);
  }
}

TEST(ScanContext, RejectsForeignDescriptors) {
  const ScanContext sc;
  ScanContextConfig small;
  small.num_sectors = 30;
  const Descriptor a = sc.describe(bin_centre_cloud(5));
  const Descriptor b = ScanContext(small).describe(bin_centre_cloud(5));
  EXPECT_THROW(sc.distance(a, b), Error);
  EXPECT_THROW(ScanContext(ScanContextConfig{0, 60, 80.0, 2.0, 3, false, 10}), Error);
}

}  // namespace
}  // namespace dsc
