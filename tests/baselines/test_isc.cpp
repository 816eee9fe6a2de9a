// Intensity Scan Context: layout, invariances, real-scan ranking, edge cases.
#include <gtest/gtest.h>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"
#include "test_util.hpp"

namespace dsc {
namespace {

using test::bin_centre_cloud;
using test::kitti_scan;
using test::rotated_z;

TEST(IntensityScanContext, LayoutMaxIntensityAndOccupancy) {
  const IntensityScanContext isc;
  PointCloud c;
  c.points.push_back({1.f, 1.f, 0.f, 0.25f});   // ring 0, sector 7
  c.points.push_back({1.f, 1.f, 5.f, 0.75f});   // same bin: max intensity
  c.points.push_back({-10.f, 0.f, 0.f, 0.0f});  // ring 2, sector 29: occupied with intensity 0
  const Descriptor d = isc.describe(c);
  ASSERT_EQ(d.rows, 20u);
  ASSERT_EQ(d.cols, 60u);
  ASSERT_EQ(d.values.size(), 1200u);
  ASSERT_EQ(d.aux.size(), 1200u + 60u);
  EXPECT_FLOAT_EQ(d.values[7], 0.75f);
  EXPECT_EQ(d.values[2 * 60 + 29], 0.f);
  EXPECT_EQ(d.aux[7], 1.f);
  EXPECT_EQ(d.aux[2 * 60 + 29], 1.f);
  int occupied = 0;
  for (int i = 0; i < 1200; ++i) occupied += d.aux[i] != 0.f;
  EXPECT_EQ(occupied, 2);
  EXPECT_FLOAT_EQ(d.aux[1200 + 7], 0.75f);  // column norm
  EXPECT_FLOAT_EQ(d.key[0], 0.75f / 60);
  EXPECT_FALSE(isc.retrieval().key_is_final);
}

TEST(IntensityScanContext, MeanIntensityOption) {
  IntensityScanContextConfig cfg;
  cfg.mean_intensity = true;
  const IntensityScanContext isc(cfg);
  PointCloud c;
  c.points.push_back({1.f, 1.f, 0.f, 0.25f});
  c.points.push_back({1.f, 1.f, 5.f, 0.75f});
  const Descriptor d = isc.describe(c);
  EXPECT_FLOAT_EQ(d.values[7], 0.5f);
  EXPECT_EQ(d.aux[7], 1.f);
}

TEST(IntensityScanContext, SelfSimilarityIsOne) {
  const IntensityScanContext isc;
  const Descriptor d = isc.describe(bin_centre_cloud(7));
  const auto m = isc.match(d, d);
  EXPECT_EQ(m.shift, 0);
  EXPECT_NEAR(m.intensity_similarity, 1.0, 1e-12);
  EXPECT_NEAR(m.geometric_similarity, 1.0, 1e-12);
  EXPECT_NEAR(isc.similarity(d, d), 1.0, 1e-12);
}

TEST(IntensityScanContext, InvariantToYawOfWholeSectors) {
  const IntensityScanContext isc;
  const PointCloud a = bin_centre_cloud(8);
  const Descriptor da = isc.describe(a), db = isc.describe(bin_centre_cloud(9));
  const auto ab = isc.match(da, db);
  for (int k : {1, 13, 30, 47}) {
    const Descriptor dr = isc.describe(rotated_z(a, 6.0 * k));
    const auto self = isc.match(dr, da);
    EXPECT_EQ(self.shift, k);
    EXPECT_NEAR(self.intensity_similarity, 1.0, 1e-9);
    EXPECT_NEAR(*isc.relative_yaw(dr, da), (k <= 30 ? 6.0 * k : 6.0 * k - 360.0) * M_PI / 180, 1e-12);
    const auto rb = isc.match(dr, db);
    EXPECT_NEAR(rb.intensity_similarity, ab.intensity_similarity, 1e-9);
    EXPECT_NEAR(rb.geometric_similarity, ab.geometric_similarity, 1e-12);
  }
}

TEST(IntensityScanContext, RealScansRankRevisitsAboveNegatives) {
  DSC_REQUIRE_SHARED_DATA();
  const IntensityScanContext isc;
  const Descriptor q = isc.describe(kitti_scan("08", 720));
  const double revisit = isc.similarity(q, isc.describe(kitti_scan("08", 1500)));
  for (int f : {0, 5, 15, 94, 95, 198, 199})
    EXPECT_GT(revisit, isc.similarity(q, isc.describe(kitti_scan("00", f)))) << f;
  const Descriptor d0 = isc.describe(kitti_scan("00", 0));
  const double near = isc.similarity(d0, isc.describe(kitti_scan("00", 1)));
  for (int f : {94, 198}) EXPECT_GT(near, isc.similarity(d0, isc.describe(kitti_scan("00", f)))) << f;
  // A half turn is exact in float: same image, shifted by 30 columns.
  const auto half = isc.match(isc.describe(rotated_z(kitti_scan("00", 0), 180.0)), d0);
  EXPECT_EQ(half.shift, 30);
  EXPECT_NEAR(half.intensity_similarity, 1.0, 1e-3);
}

TEST(IntensityScanContext, EmptyCloudMatchesNothing) {
  const IntensityScanContext isc;
  const Descriptor e = isc.describe(PointCloud{});
  ASSERT_EQ(e.values.size(), 1200u);
  const Descriptor d = isc.describe(bin_centre_cloud(10));
  EXPECT_EQ(isc.similarity(e, d), 0.0);
  EXPECT_EQ(isc.similarity(e, e), 0.0);
  EXPECT_THROW(isc.similarity(d, ScanContext().describe(bin_centre_cloud(10))), Error);
  IntensityScanContextConfig bad;
  bad.num_rings = 65;
  EXPECT_THROW(IntensityScanContext{bad}, Error);
}

}  // namespace
}  // namespace dsc
