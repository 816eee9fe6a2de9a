#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "dsc/error.hpp"
#include "dsc/segmentation.hpp"

namespace {
constexpr double kPi = 3.14159265358979323846;
// A point at range r and azimuth given in degrees.
std::pair<float, float> polar(double r, double deg) {
  return {static_cast<float>(r * std::cos(deg * kPi / 180.0)), static_cast<float>(r * std::sin(deg * kPi / 180.0))};
}
int seg(double r, double deg, const dsc::SegmentationConfig& c = {}) {
  auto [x, y] = polar(r, deg);
  return dsc::segment_of(x, y, c);
}
}  // namespace

TEST(Segmentation, HandPlacedPointsLandInExpectedBins) {
  const dsc::SegmentationConfig c;  // 60 x 20, 60 m: 6 deg sectors, 3 m rings
  const int Nr = 20;
  EXPECT_EQ(seg(1.5, 3.0), 0 * Nr + 0);
  EXPECT_EQ(seg(4.5, 3.0), 0 * Nr + 1);
  EXPECT_EQ(seg(1.5, 9.0), 1 * Nr + 0);
  EXPECT_EQ(seg(59.0, 357.0), 59 * Nr + 19);
  EXPECT_EQ(seg(31.5, 183.0), 30 * Nr + 10);  // left-behind: theta in (pi, 2pi) after wrap
  EXPECT_EQ(seg(10.0, -3.0), 59 * Nr + 3);    // negative azimuth wraps to [0, 2pi)
  EXPECT_EQ(seg(10.0, 90.0 + 3.0), 15 * Nr + 3);
}

TEST(Segmentation, EdgesAreClosedBelow) {
  const dsc::SegmentationConfig c;
  // On the x axis: theta exactly 0 -> sector 0. Ring edges at exact multiples of 3 m.
  EXPECT_EQ(dsc::segment_of(3.0f, 0.0f, c), 1);
  EXPECT_EQ(dsc::segment_of(6.0f, 0.0f, c), 2);
  EXPECT_EQ(dsc::segment_of(0.0f, 0.0f, c), 0);  // the origin: ring 0, sector 0
  // Lmax itself is kept in the last ring; beyond it is dropped.
  EXPECT_EQ(dsc::segment_of(60.0f, 0.0f, c), 19);
  EXPECT_EQ(dsc::segment_of(60.01f, 0.0f, c), dsc::kNoSegment);
  // On the negative x axis theta = pi exactly: sector 30.
  EXPECT_EQ(dsc::segment_of(-1.0f, 0.0f, c), 30 * 20);
  // Just below the x axis theta is close to 2pi: last sector, never Ns.
  EXPECT_EQ(dsc::segment_of(1.0f, -1e-30f, c), 59 * 20);
}

TEST(Segmentation, NonFiniteIsDropped) {
  const dsc::SegmentationConfig c;
  EXPECT_EQ(dsc::segment_of(std::numeric_limits<float>::quiet_NaN(), 1.f, c), dsc::kNoSegment);
  EXPECT_EQ(dsc::segment_of(1.f, std::numeric_limits<float>::infinity(), c), dsc::kNoSegment);
  dsc::PointCloud cloud;
  cloud.points = {{1.f, 0.f, std::numeric_limits<float>::quiet_NaN(), 0.f}, {1.f, 0.f, 0.f, 0.f}};
  auto idx = dsc::segment_indices(cloud, c);
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0], dsc::kNoSegment);
  EXPECT_EQ(idx[1], 0);
}

TEST(Segmentation, ConfigurableGrid) {
  dsc::SegmentationConfig c;
  c.num_sectors = 4;
  c.num_rings = 2;
  c.max_range = 10.0;
  EXPECT_EQ(c.num_segments(), 8);
  EXPECT_EQ(seg(2.0, 45.0, c), 0);
  EXPECT_EQ(seg(7.0, 135.0, c), 1 * 2 + 1);
  EXPECT_EQ(seg(7.0, 315.0, c), 3 * 2 + 1);
  c.num_rings = 0;
  EXPECT_THROW(c.validate(), dsc::Error);
}
