// The shipped model (models/dsc-default.dscm) on real KITTI scans: one describe at any heading,
// and the real reverse revisit of KITTI 08 found among the 13 real scans, as recorded, turned,
// and cut to 16 beams. Skipped without ../shared/data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/dsc_method.hpp"
#include "dsc/io.hpp"
#include "test_clouds.hpp"
#include "test_data.hpp"

namespace {

using dsc::DscMethod;
using dsc::PointCloud;

// DSC_TEST_MODEL names another model file to hold to the same checks (a candidate).
const DscMethod& shipped() {
  static const DscMethod m = [] {
    const char* other = std::getenv("DSC_TEST_MODEL");
    return DscMethod::load(other && *other ? std::filesystem::path(other)
                                           : dsc::test::source_dir() / "models/dsc-default.dscm");
  }();
  return m;
}

// Every 4th of the HDL-64E's 64 beams (a 16-beam scan): a point's beam is the HDL-64E S2
// elevation nearest to its own.
PointCloud cut_to_16_beams(const PointCloud& cloud) {
  std::vector<double> elev;
  for (int i = 0; i < 32; ++i) elev.push_back(2.0 - i / 3.0);
  for (int i = 0; i < 32; ++i) elev.push_back(-8.83 - i * (24.9 - 8.83) / 31.0);
  PointCloud out = cloud;
  out.points.clear();
  for (const auto& p : cloud.points) {
    const double e = std::atan2(p.z, std::hypot(p.x, p.y)) * 180 / M_PI;
    int best = 0;
    for (int b = 1; b < 64; ++b)
      if (std::abs(elev[b] - e) < std::abs(elev[best] - e)) best = b;
    if (best % 4 == 0) out.points.push_back(p);
  }
  return out;
}

double distance(const dsc::Descriptor& a, const dsc::Descriptor& b) { return -shipped().similarity(a, b); }

// The 13 real scans: KITTI 00 frames 0-5, 15, 94, 95, 198, 199 and the 08 reverse revisit
// 720 / 1500 (3.1 m apart, ~150 deg turned, 81 s later).
std::vector<PointCloud> real_set() {
  std::vector<PointCloud> s;
  for (int f : {0, 1, 2, 3, 4, 5, 15, 94, 95, 198, 199}) s.push_back(dsc::test::kitti_scan("00", f));
  s.push_back(dsc::test::kitti_scan("08", 720));
  s.push_back(dsc::test::kitti_scan("08", 1500));
  return s;
}

// How many of the 54 real negatives (pairs > 20 m apart: every 08 scan with every 00 scan, and
// the 00 groups {0-5, 15}, {94, 95}, {198, 199} with each other) score closer than the revisit.
int negatives_above_the_revisit(const std::vector<dsc::Descriptor>& d) {
  const double revisit = distance(d[11], d[12]);
  auto group = [](std::size_t i) { return i < 7 ? 0 : i < 9 ? 1 : i < 11 ? 2 : 3; };
  int above = 0, negatives = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j) {
      if (group(i) == group(j)) continue;
      ++negatives;
      above += distance(d[i], d[j]) < revisit;
    }
  EXPECT_EQ(negatives, 54);  // 7 x 2 + 7 x 2 + 2 x 2 across the 00 groups, 2 x 11 for 08
  return above;
}

}  // namespace

TEST(ShippedModel, OneDescribeAtAnyHeadingOnARealScan) {
  DSC_REQUIRE_SHARED_DATA();
  const PointCloud scan = dsc::test::kitti_scan("00", 0);
  const auto base = shipped().describe(scan);
  // Scale: the same describe of another real place (00/94, > 58 m away).
  const double apart = distance(base, shipped().describe(dsc::test::kitti_scan("00", 94)));
  double worst = 0;
  for (double deg : {7.0, 15.0, 37.0, 90.0, 101.5, 180.0, -63.3, -151.0}) {
    const double d = distance(base, shipped().describe(dsc::test::rotated_z(scan, deg)));
    // Turns by whole layout sectors (15 deg) that are also whole segmentation sectors (6 deg):
    // the same segments, the grid circularly shifted, so the same descriptor.
    if (std::fmod(std::abs(deg), 30.0) == 0.0) {
      EXPECT_LT(d, 1e-4) << deg << " deg";
    }
    worst = std::max(worst, d);
  }
  // Other turns re-segment the scan. Measured with the shipped model: worst 0.265 (-63.3 deg),
  // 0.20-0.23 for the others; another place is 0.709 away.
  EXPECT_LT(worst, 0.5 * apart) << "worst turned distance " << worst << ", another place " << apart;
}

TEST(ShippedModel, RealReverseRevisitAboveAllRealNegatives) {
  DSC_REQUIRE_SHARED_DATA();
  const auto scans = real_set();
  std::vector<dsc::Descriptor> plain, rotated, beams16;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    plain.push_back(shipped().describe(scans[i]));
    rotated.push_back(shipped().describe(dsc::test::rotated_z(scans[i], 17.0 + 41.0 * static_cast<double>(i))));
    beams16.push_back(shipped().describe(cut_to_16_beams(scans[i])));
  }
  // Measured with the shipped model (its yaw signatures weighed in): no real negative ranks
  // above the revisit, as recorded, turned or at 16 beams. Compared by L2 alone (dsc-nosig), 2
  // rank above it as recorded.
  EXPECT_EQ(negatives_above_the_revisit(plain), 0);
  EXPECT_EQ(negatives_above_the_revisit(rotated), 0);
  EXPECT_EQ(negatives_above_the_revisit(beams16), 0);
}

// describe_points reads points in place (the Python binding's path): the same bytes as describe()
// on a cloud holding them, with and without the canonical heading, on a sub-range and on none.
TEST(ShippedModel, DescribePointsInPlaceEqualsDescribe) {
  DSC_REQUIRE_SHARED_DATA();
  const PointCloud scan = dsc::test::kitti_scan("00", 0);
  for (const DscMethod& m : {shipped(), shipped().with_canonical_heading(true)}) {
    const auto whole = m.describe(scan);
    const auto in_place = m.describe_points(scan.points.data(), scan.size());
    EXPECT_EQ(in_place.values, whole.values) << m.name();
    EXPECT_EQ(in_place.key, whole.key) << m.name();
    EXPECT_EQ(in_place.aux, whole.aux) << m.name();
    PointCloud tail;
    tail.points.assign(scan.points.begin() + 1000, scan.points.end());
    EXPECT_EQ(m.describe_points(scan.points.data() + 1000, scan.size() - 1000).values, m.describe(tail).values);
    EXPECT_EQ(m.describe_points(nullptr, 0).values, m.describe(PointCloud{}).values) << m.name();
  }
}

// The shipped model carries the verification gate chosen for its similarity on validation
// (docs/loop_closure.md): `dsc loop` registers only candidates within it.
TEST(ShippedModel, CarriesItsVerificationGate) {
  const auto m = DscMethod::load(dsc::test::source_dir() / "models/dsc-default.dscm");
  EXPECT_EQ(m.signature_weight(), 0.5);
  ASSERT_TRUE(m.loop_threshold());
  EXPECT_EQ(*m.loop_threshold(), double(0.71f));
  EXPECT_FALSE(m.with_signature_weight(0.0).loop_threshold());  // dsc-nosig: no gate chosen
}
