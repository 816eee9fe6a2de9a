// Semantic Scan Context: hand-made scenes with known class images and known poses (the yaw and
// translation search on a scene turned and shifted by a known amount), invariances, and the
// real reverse revisit of KITTI 08 with its real SemanticKITTI labels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "dsc/baselines.hpp"
#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/semantic.hpp"
#include "test_util.hpp"

using namespace dsc;
namespace sem = dsc::semantic;

namespace {

void add(PointCloud& c, double x, double y, double z, std::uint16_t label) {
  c.points.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z), 0.f});
  c.labels.push_back(label);
}

// A street in the sensor frame: road around the sensor, sidewalks, terrain (dense, as a real
// scan's ground is: a sparse random ground changes bins under any small misalignment), two
// building rows with gaps,
// a fence, poles, trunks and signs at irregular places (so that no shift or translation but the
// true one lines them up), and a parked car. Seeded jitter.
PointCloud street(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud c;
  for (double x = -45; x < 45; x += 0.3)  // road and sidewalks, terrain behind (a 0.3 m grid)
    for (double y = -29; y < 29; y += 0.3) {
      const double ay = std::abs(y) + 0.02 * u(rng);
      add(c, x + 0.02 * u(rng), y, -1.73, ay < 5.5 ? sem::kRoad : ay < 8 ? sem::kSidewalk : sem::kTerrain);
    }
  // Buildings: facades at y = +12 (x in gaps) and y = -14 (other gaps), points along the facade.
  for (double x = -42; x < 42; x += 0.3) {
    const bool left_gap = std::fmod(x + 100, 17.0) < 4.0, right_gap = std::fmod(x + 100, 23.0) < 6.0;
    for (double z = -1.5; z < 6; z += 1.5) {
      if (!left_gap) add(c, x, 12 + 0.4 * std::sin(x), z, sem::kBuilding);
      if (!right_gap) add(c, x, -14 - 0.5 * std::cos(0.7 * x), z, sem::kBuilding);
    }
  }
  for (double y = -30; y < -16; y += 0.2) add(c, 30, y, -1.0, sem::kFence);  // a fence across the right
  const double poles[][2] = {{-31, 7.2}, {-12.5, 7.0}, {3.5, -7.4}, {17, 7.3}, {26.5, -7.1}, {38, 7.5}};
  for (const auto& p : poles)
    for (double z = -1.7; z < 4; z += 0.1) add(c, p[0], p[1], z, sem::kPole);
  const double trunks[][2] = {{-22, -9.5}, {-5, 9.2}, {9, -9.8}, {33, 9.6}, {-37, -10.1}};
  for (const auto& t : trunks)
    for (double z = -1.7; z < 1.5; z += 0.1) add(c, t[0], t[1], z, sem::kTrunk);
  for (int k = 0; k < 8; ++k) add(c, 20 + 0.1 * k, -7.6, 1.0, sem::kTrafficSign);
  for (int k = 0; k < 200; ++k) add(c, 6 + 4 * u(rng), 4 + 1.8 * u(rng), -1.0 + u(rng), sem::kCar);
  return c;
}

// Every point moved by the rigid motion p' = R(yaw) p + t (yaw in degrees).
PointCloud moved(const PointCloud& in, double yaw_deg, double tx, double ty) {
  const double a = yaw_deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  PointCloud out = in;
  for (auto& p : out.points) {
    const double x = p.x, y = p.y;
    p.x = static_cast<float>(c * x - s * y + tx);
    p.y = static_cast<float>(s * x + c * y + ty);
  }
  return out;
}

}  // namespace

TEST(SemanticScanContext, ClassImageOfHandMadeBins) {
  SemanticScanContextConfig cfg;
  cfg.point_cell = 0;  // every point kept
  const SemanticScanContext ssc(cfg);
  PointCloud c;
  // Sector of (x, y): floor((pi + atan2(y, x)) / 1 degree); ring: floor(range / 1 m).
  add(c, 10.5, 0.05, 0, sem::kRoad);       // ring 10, sector 180 (just above 0 degrees)
  add(c, 10.5, 0.06, 0, sem::kBuilding);   // same bin: building outranks road
  add(c, -2.5, -0.02, 0, sem::kVegetation);  // ring 2, sector 0 (just above -180 degrees)
  add(c, -2.5, -0.03, 0, sem::kTerrain);   // same bin: vegetation outranks terrain
  add(c, 0.0, 30.5, 0, sem::kCar);         // cars never show
  add(c, 0.05, 49.99, 0, sem::kPole);      // ring 49, sector 269 (atan2 just below 90 degrees)
  add(c, -30.0, -40.0, 0, sem::kPole);     // range 50: outside the image, in the signature (sector 53)
  add(c, -20.5, 0.0, 0, sem::kFence);      // atan2 = +pi exactly: sector 360, outside (as SSC)
  const Descriptor d = ssc.describe(c);
  ASSERT_EQ(d.rows, 50u);
  ASSERT_EQ(d.cols, 360u);
  auto at = [&](int r, int s) { return static_cast<int>(d.values[static_cast<std::size_t>(r) * 360 + s]); };
  EXPECT_EQ(at(10, 180), sem::kTBuilding);
  EXPECT_EQ(at(2, 0), sem::kTVegetation);
  EXPECT_EQ(at(49, 269), sem::kTPole);
  int non_empty = 0;
  for (float v : d.values) non_empty += v != 0.f;
  EXPECT_EQ(non_empty, 3);
  // The same image from class_image(); key: one building and one vegetation bin of 5 x 360 in
  // groups 2 and 0, one pole bin in group 9.
  const auto img = ssc.class_image(c);
  for (std::size_t k = 0; k < img.size(); ++k) ASSERT_EQ(img[k], static_cast<std::uint8_t>(d.values[k])) << k;
  ASSERT_EQ(d.key.size(), 110u);
  const float unit = 1.f / 1800.f;
  EXPECT_FLOAT_EQ(d.key[2 * 11 + (sem::kTBuilding - sem::kTRoad)], unit);
  EXPECT_FLOAT_EQ(d.key[0 * 11 + (sem::kTVegetation - sem::kTRoad)], unit);
  EXPECT_FLOAT_EQ(d.key[9 * 11 + (sem::kTPole - sem::kTRoad)], unit);
  // Range signature: the building and the two poles (any range), the fence's sector 360 dropped.
  EXPECT_FLOAT_EQ(d.aux[3 * 180], std::sqrt(10.5f * 10.5f + 0.06f * 0.06f));
  EXPECT_FLOAT_EQ(d.aux[3 * 269 + 1], 0.05f);
  EXPECT_FLOAT_EQ(d.aux[3 * 53], 50.f);
  EXPECT_FLOAT_EQ(d.aux[3 * 53 + 2], -40.f);
  int structure = 0;
  for (int s = 0; s < 360; ++s) structure += d.aux[3 * s] > 0;
  EXPECT_EQ(structure, 3);
  // Kept points: every point but the car (x, y, class), within 50 + 5 sqrt 2 m.
  EXPECT_EQ(d.aux.size(), 3u * 360u + 3u * 7u);
}

TEST(SemanticScanContext, SelfScoreIsOneAndEmptyMatchesNothing) {
  const SemanticScanContext ssc;
  const Descriptor a = ssc.describe(street(1));
  EXPECT_DOUBLE_EQ(ssc.similarity(a, a), 1.0);
  const auto al = ssc.align(a, a);
  EXPECT_EQ(al.shift, 0);
  EXPECT_NEAR(al.x, 0.0, 1e-6);  // shift 0 is a turn by 360 degrees: sin(2 pi) is not 0
  EXPECT_NEAR(al.y, 0.0, 1e-6);
  const Descriptor e = ssc.describe(PointCloud{});
  EXPECT_EQ(e.values.size(), 50u * 360u);
  EXPECT_DOUBLE_EQ(ssc.similarity(e, e), 0.0);
  EXPECT_GE(ssc.similarity(a, e), 0.0);
  EXPECT_LT(ssc.similarity(a, e), 0.01);
}

TEST(SemanticScanContext, RecoversAKnownYawAndTranslation) {
  const SemanticScanContext ssc;
  const PointCloud scene = street(2);
  const Descriptor a = ssc.describe(scene);
  // b = the scene seen from a sensor at (tx, ty) turned by yaw: p_b = R(-yaw) (p_a - t).
  // Measured: a pure turn is found exactly; under a translation the fast yaw search (range
  // signatures, which a translation distorts) is off by up to 3 sectors and the ICP leaves up
  // to 0.61 m along the street (facades slide along x; poles, trunks and gaps hold it) and
  // 0.06 m across. The pose is still good enough to beat no translation by 0.04 - 0.13.
  struct Case { double yaw_deg, tx, ty; };
  for (const Case k : {Case{40.0, 0.0, 0.0}, Case{-150.0, 0.0, 0.0}, Case{0.0, 1.5, -1.0}, Case{0.0, 3.0, 1.0},
                       Case{30.0, 1.6, -1.1}, Case{-150.0, -2.0, 1.5}, Case{180.0, 2.5, 0.8}, Case{-100.0, -1.0, -2.0}}) {
    const PointCloud b_cloud = moved(moved(scene, 0, -k.tx, -k.ty), -k.yaw_deg, 0, 0);
    const Descriptor b = ssc.describe(b_cloud);
    const auto al = ssc.align(a, b);
    const bool turn_only = k.tx == 0.0 && k.ty == 0.0;
    // p_a = R(yaw) p_b + t.
    const double dyaw_deg = std::remainder(al.yaw * 180.0 / M_PI - k.yaw_deg, 360.0);
    EXPECT_LE(std::abs(dyaw_deg), turn_only ? 1e-9 : 3.0 + 1e-9) << k.yaw_deg;
    EXPECT_NEAR(al.x, k.tx, turn_only ? 1e-4 : 0.75) << k.yaw_deg << " " << k.tx;
    EXPECT_NEAR(al.y, k.ty, turn_only ? 1e-4 : 0.15) << k.yaw_deg << " " << k.ty;
    EXPECT_NEAR(*ssc.relative_yaw(a, b), al.yaw, 1e-12);
    const double s = ssc.similarity(a, b);
    EXPECT_GT(s, turn_only ? 0.999 : 0.75) << k.yaw_deg;
    if (!turn_only) {  // without the translation the shifted scenes match worse
      auto no_t = al;
      no_t.x = no_t.y = 0;
      EXPECT_LT(ssc.score_at(a, b, no_t), s - 0.03) << k.yaw_deg;
      auto truth = al;  // and the true pose matches best
      truth.yaw = k.yaw_deg * M_PI / 180.0;
      truth.x = k.tx;
      truth.y = k.ty;
      EXPECT_GT(ssc.score_at(a, b, truth), 0.999) << k.yaw_deg;
    }
  }
}

TEST(SemanticScanContext, YawByWholeSectorsIsExact) {
  // Rotating by whole degrees about the sensor turns the image by whole sectors: after the yaw
  // search the score is that of the unrotated pair (1 for the scene against itself).
  SemanticScanContextConfig cfg;
  cfg.point_cell = 0;
  const SemanticScanContext ssc(cfg);
  const PointCloud scene = street(3);
  const Descriptor a = ssc.describe(scene);
  for (double deg : {1.0, 37.0, 90.0, 180.0, -100.0}) {
    const Descriptor b = ssc.describe(moved(scene, deg, 0, 0));
    const auto al = ssc.align(a, b);
    EXPECT_EQ(al.shift, static_cast<int>(std::lround(std::fmod(deg + 360.0, 360.0)))) << deg;
    EXPECT_GT(ssc.similarity(a, b), 0.97) << deg;  // points near sector edges may change bins
  }
}

TEST(SemanticScanContext, NeedsLabelsAndRejectsForeignDescriptors) {
  const SemanticScanContext ssc;
  PointCloud unlabelled;
  unlabelled.points.push_back({1, 2, 0, 0});
  EXPECT_THROW(ssc.describe(unlabelled), Error);
  const Descriptor a = ssc.describe(street(4));
  const Descriptor sc = ScanContext().describe(street(4));
  EXPECT_THROW(ssc.similarity(a, sc), Error);
  SemanticScanContextConfig bad;
  bad.key_ring_group = 7;  // not a divisor of 50
  EXPECT_THROW(SemanticScanContext{bad}, Error);
  EXPECT_EQ(make_baseline("ssc")->name(), "ssc");
}

namespace {

SemanticScanContext ssc_nicp() {
  SemanticScanContextConfig cfg;
  cfg.pre_align = false;
  return SemanticScanContext(cfg);
}

// Bin agreement of a's class image with b's turned by `shift` sectors (a's sector j against
// b's sector j + shift), written out.
double agreement_at(const Descriptor& a, const Descriptor& b, int shift) {
  int valid = 0, equal = 0;
  for (int r = 0; r < 50; ++r)
    for (int j = 0; j < 360; ++j) {
      const float ca = a.values[static_cast<std::size_t>(r) * 360 + j];
      const float cb = b.values[static_cast<std::size_t>(r) * 360 + (j + shift) % 360];
      if (ca == 0.f && cb == 0.f) continue;
      ++valid;
      equal += ca == cb;
    }
  return valid ? static_cast<double>(equal) / valid : 0.0;
}

// A point at the centre of bin (ring, sector): range ring + 0.5 m, azimuth -180 + sector + 0.5
// degrees (sector = floor((pi + atan2(y, x)) / 1 degree)).
void add_at_bin(PointCloud& c, int ring, int sector, std::uint16_t label) {
  const double a = (-180.0 + sector + 0.5) * M_PI / 180.0, r = ring + 0.5;
  add(c, r * std::cos(a), r * std::sin(a), 0, label);
}

}  // namespace

TEST(SemanticScanContextNicp, HandMadeBinsMatchAtTheirTurn) {
  const SemanticScanContext nicp = ssc_nicp();
  EXPECT_EQ(nicp.name(), "ssc-nicp");
  PointCloud a, b;
  add_at_bin(a, 10, 100, sem::kBuilding);
  add_at_bin(a, 5, 200, sem::kPole);
  add_at_bin(a, 30, 350, sem::kVegetation);
  // b: the same bins 30 sectors on (wrapping for the last), plus one bin that a lacks.
  add_at_bin(b, 10, 130, sem::kBuilding);
  add_at_bin(b, 5, 230, sem::kPole);
  add_at_bin(b, 30, 20, sem::kVegetation);
  add_at_bin(b, 40, 0, sem::kFence);
  const Descriptor da = nicp.describe(a), db = nicp.describe(b);
  // Shift 30: 3 agreeing bins among the 4 non-empty in either image.
  const auto [score, shift] = nicp.shift_match(da, db);
  EXPECT_EQ(shift, 30);
  EXPECT_DOUBLE_EQ(score, 0.75);
  EXPECT_DOUBLE_EQ(nicp.similarity(da, db), 0.75);
  EXPECT_NEAR(*nicp.relative_yaw(da, db), -30.0 * M_PI / 180.0, 1e-12);
  // The other way round: shift 330, same score. Against itself 1; empty images 0.
  EXPECT_EQ(nicp.shift_match(db, da).second, 330);
  EXPECT_DOUBLE_EQ(nicp.similarity(db, da), 0.75);
  EXPECT_DOUBLE_EQ(nicp.similarity(da, da), 1.0);
  const Descriptor e = nicp.describe(PointCloud{});
  EXPECT_DOUBLE_EQ(nicp.similarity(e, e), 0.0);
  EXPECT_DOUBLE_EQ(nicp.similarity(da, e), 0.0);
  // No points kept: aux is the range signature alone.
  EXPECT_EQ(da.aux.size(), 3u * 360u);
  EXPECT_EQ(make_baseline("ssc-nicp")->name(), "ssc-nicp");
  EXPECT_THROW(nicp.similarity(da, ScanContext().describe(a)), Error);
  // More rings than one 64-bit mask holds (the plain loop): the same match.
  SemanticScanContextConfig wide;
  wide.pre_align = false;
  wide.num_rings = 70;
  wide.max_radius = 70;
  const SemanticScanContext nicp70(wide);
  const auto [score70, shift70] = nicp70.shift_match(nicp70.describe(a), nicp70.describe(b));
  EXPECT_EQ(shift70, 30);
  EXPECT_DOUBLE_EQ(score70, 0.75);
}

TEST(SemanticScanContextNicp, DiffersFromSscExactlyByThePreAlignment) {
  const SemanticScanContext ssc, nicp = ssc_nicp();
  const PointCloud scene = street(2);
  const Descriptor a = ssc.describe(scene), an = nicp.describe(scene);
  // Same image, same key, same signature: only the points SSC re-bins are left out.
  EXPECT_EQ(an.values, a.values);
  EXPECT_EQ(an.key, a.key);
  ASSERT_GT(a.aux.size(), an.aux.size());
  EXPECT_TRUE(std::equal(an.aux.begin(), an.aux.end(), a.aux.begin()));
  // The scene seen from 3 m along the street and 1 m across: SSC's ICP finds the translation,
  // SSC-NICP can only turn the image. At the identity pose both score the same pair alike.
  const PointCloud shifted = moved(scene, 0, -3.0, -1.0);
  const Descriptor b = ssc.describe(shifted), bn = nicp.describe(shifted);
  EXPECT_DOUBLE_EQ(ssc.score_at(a, b, SscAlignment{}), agreement_at(an, bn, 0));
  double best = -1;
  int best_shift = -1;
  for (int i = 0; i < 360; ++i)
    if (const double v = agreement_at(an, bn, i); v > best) best = v, best_shift = i;
  const auto [score, shift] = nicp.shift_match(an, bn);
  EXPECT_DOUBLE_EQ(score, best);
  EXPECT_EQ(shift, best_shift);
  EXPECT_GT(ssc.similarity(a, b), score + 0.05);
  // A pure turn by whole degrees is what SSC-NICP handles: the image turns by whole sectors.
  for (double deg : {37.0, -150.0}) {
    const Descriptor t = nicp.describe(moved(scene, deg, 0, 0));
    EXPECT_EQ(nicp.shift_match(an, t).second, static_cast<int>(std::lround(std::fmod(deg + 360.0, 360.0)))) << deg;
    EXPECT_GT(nicp.similarity(an, t), 0.97) << deg;
    EXPECT_NEAR(*nicp.relative_yaw(an, t), -deg * M_PI / 180.0, 1e-9) << deg;
  }
}

TEST(SemanticScanContext, PointCellMergesWithoutChangingTheRanking) {
  SemanticScanContextConfig exact;
  exact.point_cell = 0;
  const SemanticScanContext full(exact), merged;
  const PointCloud scene = street(5), other = moved(street(6), 70, 3, 0);
  const PointCloud revisit = moved(moved(scene, 0, -1.0, 0.7), 25, 0, 0);
  const double fp = full.similarity(full.describe(scene), full.describe(revisit));
  const double mp = merged.similarity(merged.describe(scene), merged.describe(revisit));
  EXPECT_NEAR(fp, mp, 0.03);
  EXPECT_LT(merged.describe(scene).aux.size(), full.describe(scene).aux.size());
  EXPECT_GT(mp, merged.similarity(merged.describe(scene), merged.describe(other)));
}

TEST(SemanticScanContext, RealReverseRevisitOfKitti08) {
  DSC_REQUIRE_SHARED_DATA();
  const auto seq = dsc::test::shared_data() / "kitti" / "sequences";
  auto labelled = [&](const std::string& s, const char* f) {
    return io::read_labelled_kitti_bin(seq / s / "velodyne" / (std::string(f) + ".bin"),
                                       seq / s / "labels" / (std::string(f) + ".label"));
  };
  const PointCloud q = labelled("08", "001500"), db = labelled("08", "000720");
  const SemanticScanContext ssc;
  const Descriptor dq = ssc.describe(q), ddb = ssc.describe(db);
  const auto al = ssc.align(dq, ddb);
  const double s = ssc.similarity(dq, ddb);
  // Ground truth (poses.txt, Tr): 720's sensor in 1500's frame at (-2.85, -0.61) m, turned by
  // 148.54 degrees. Measured: 149 degrees, (-2.26, -0.47) m, score 0.674 (0.676 with every
  // point kept, point_cell 0).
  EXPECT_NEAR(al.yaw * 180.0 / M_PI, 148.54, 2.0);
  EXPECT_NEAR(al.x, -2.85, 0.8);
  EXPECT_NEAR(al.y, -0.61, 0.4);
  EXPECT_GT(s, 0.6);
  EXPECT_DOUBLE_EQ(ssc.similarity(dq, dq), 1.0);
  // No other scan of the shared data has labels: the negatives are the two real scans moved
  // 20 m and 30 m (the same street seen from elsewhere), which the revisit must outrank.
  for (const double shift : {20.0, 30.0}) {
    EXPECT_LT(ssc.similarity(dq, ssc.describe(moved(db, 0, shift, 0))), s - 0.3) << shift;
    EXPECT_LT(ssc.similarity(ddb, ssc.describe(moved(q, 0, 0, shift))), s - 0.3) << shift;
  }
  RecordProperty("score", std::to_string(s));
}
