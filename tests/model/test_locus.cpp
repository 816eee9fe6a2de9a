// Locus's stages around its segment descriptor: ground removal and Euclidean clustering on
// hand-made scenes, spatial and temporal pooling, correspondences, second-order pooling and the
// power Euclidean transform, each against values worked out by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <unistd.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/fnv1a.hpp"
#include "dsc/io.hpp"
#include "dsc/locus.hpp"
#include "locus_golden.hpp"
#include "test_data.hpp"

using namespace dsc;
using namespace dsc::locus;
using Eigen::Vector3f;
using dsc::test::expect_locus_golden;
using dsc::test::print_locus_golden;

namespace {

// A flat ground at z = -1.73 (0.25 m grid out to 30 m) and, standing on it, boxes of points
// (a 0.1 m lattice on their surfaces), with seeded jitter on the ground.
PointCloud ground_and_boxes(const std::vector<std::array<float, 6>>& boxes, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.02f, 0.02f);
  PointCloud c;
  for (float x = -30; x < 30; x += 0.25f)
    for (float y = -30; y < 30; y += 0.25f) c.points.push_back({x, y, -1.73f + u(rng), 0.f});
  for (const auto& b : boxes)  // x0, y0, z0, x1, y1, z1: the box's surface
    for (float x = b[0]; x <= b[3] + 1e-4f; x += 0.1f)
      for (float y = b[1]; y <= b[4] + 1e-4f; y += 0.1f)
        for (float z = b[2]; z <= b[5] + 1e-4f; z += 0.1f) {
          const bool face = x < b[0] + 0.05f || x > b[3] - 0.05f || y < b[1] + 0.05f || y > b[4] - 0.05f ||
                            z > b[5] - 0.05f;
          if (face) c.points.push_back({x, y, z, 0.f});
        }
  return c;
}

Features rows(std::initializer_list<std::initializer_list<float>> r) {
  Features f(static_cast<Eigen::Index>(r.size()), static_cast<Eigen::Index>(r.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : r) {
    Eigen::Index j = 0;
    for (float v : row) f(i, j++) = v;
    ++i;
  }
  return f;
}

}  // namespace

TEST(Locus, GroundMaskByHeightAboveTheCellsLowestPoint) {
  PointCloud c;
  c.points = {{0.5f, 0.5f, -1.7f, 0}, {0.6f, 0.5f, -1.45f, 0}, {0.7f, 0.5f, -1.35f, 0},  // one 2 m cell
              {5.f, 5.f, 3.f, 0},                                                       // alone: its own lowest
              {60.f, 0.f, -1.7f, 0}, {NAN, 0.f, 0.f, 0}};                               // out of range, not finite
  const auto g = ground_mask(c);
  EXPECT_EQ(g, (std::vector<bool>{true, true, false, true, false, false}));
}

TEST(Locus, EuclideanClustersAreChainsWithinTheTolerance) {
  // Points along x: 0, 0.4, 0.8 chain up (steps 0.4 <= 0.5); 1.4 is 0.6 away: a new cluster;
  // 1.85 joins it; 10 alone; the same distances across a grid cell border (x = 0.5).
  std::vector<Vector3f> p = {{0, 0, 0}, {0.4f, 0, 0}, {0.8f, 0, 0}, {1.4f, 0, 0}, {1.85f, 0, 0}, {10, 0, 0},
                             {0.45f, 3, 0}, {0.55f, 3, 0.45f}};
  EXPECT_EQ(euclidean_clusters(p, 0.5), (std::vector<int>{0, 0, 0, 1, 1, 2, 3, 3}));
  // Exactly the tolerance connects.
  EXPECT_EQ(euclidean_clusters({{0, 0, 0}, {0.5f, 0, 0}}, 0.5), (std::vector<int>{0, 0}));
  EXPECT_TRUE(euclidean_clusters({}, 0.5).empty());
  EXPECT_THROW(euclidean_clusters(p, 0.0), Error);
}

TEST(Locus, SegmentsOfBoxesOnTheGround) {
  // Three boxes; the second and third 0.3 m apart (one segment), the first 5 m away.
  const PointCloud c = ground_and_boxes({{{5, 5, -1.73f, 6, 6, 0}}, {{-8, 2, -1.73f, -7, 3, 1}}, {{-6.7f, 2, -1.73f, -6, 3, 1}}});
  const auto segs = segment_cloud(c);
  ASSERT_EQ(segs.size(), 2u);
  // Ordered by first voxel key: x = -8 first. Centroids: the boxes above the ground band.
  EXPECT_NEAR(segs[0].centroid.x(), -7.0f, 0.15f);
  EXPECT_NEAR(segs[0].centroid.y(), 2.5f, 0.05f);
  EXPECT_NEAR(segs[1].centroid.x(), 5.5f, 0.05f);
  EXPECT_NEAR(segs[1].centroid.y(), 5.5f, 0.05f);
  for (const auto& s : segs)
    for (const auto& p : s.points) EXPECT_GT(p.z(), -1.73f + 0.3f - 0.1f);  // nothing of the ground
  // The same scene with the points shuffled: the same segments.
  PointCloud shuffled = c;
  std::mt19937 rng(7);
  std::shuffle(shuffled.points.begin(), shuffled.points.end(), rng);
  const auto again = segment_cloud(shuffled);
  ASSERT_EQ(again.size(), segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    EXPECT_EQ(again[i].points.size(), segs[i].points.size());
    EXPECT_LT((again[i].centroid - segs[i].centroid).norm(), 1e-5f);
  }
  // Too small a cluster is dropped; an empty scan has no segment; a bad config is refused.
  SegmentationConfig big;
  big.min_voxels = 100000;
  big.max_voxels = 100000;
  EXPECT_TRUE(segment_cloud(c, big).empty());
  EXPECT_TRUE(segment_cloud(PointCloud{}).empty());
  SegmentationConfig bad;
  bad.voxel = 0;
  EXPECT_THROW(segment_cloud(c, bad), Error);
}

TEST(Locus, SpatialPoolingOverTheNearestSegments) {
  // Four segments on a line at x = 0, 1, 3, 7; features 1-d.
  const std::vector<Vector3f> c = {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {7, 0, 0}};
  const Features f = rows({{0.f}, {10.f}, {20.f}, {40.f}});
  // k = 1: each segment takes its nearest one's feature.
  const Features s1 = spatial_pool(f, c, 1);
  EXPECT_FLOAT_EQ(s1(0, 0), 10.f);
  EXPECT_FLOAT_EQ(s1(1, 0), 0.f);   // 0 (1 m) before 20 (2 m)
  EXPECT_FLOAT_EQ(s1(2, 0), 10.f);  // 1 (2 m) before 7 (4 m)
  EXPECT_FLOAT_EQ(s1(3, 0), 20.f);
  // k = 2 for segment 0: neighbours 10 and 20 at feature distances 10 and 20, weights
  // e^-1 / (e^-1 + e^-2) and e^-2 / (...), beta 0.1.
  const Features s2 = spatial_pool(f, c, 2);
  const double w1 = std::exp(-1.0) / (std::exp(-1.0) + std::exp(-2.0));
  EXPECT_NEAR(s2(0, 0), w1 * 10 + (1 - w1) * 20, 1e-5);
  // Not more segments than k: refused.
  EXPECT_THROW(spatial_pool(f, c, 4), Error);
  EXPECT_THROW(spatial_pool(f, {c[0]}, 1), Error);
}

TEST(Locus, TemporalPoolingFollowsTheCorrespondenceChain) {
  const Features now = rows({{1.f, 0.f}, {0.f, 1.f}});
  const std::vector<Features> past = {rows({{0.f, 2.f}, {3.f, 0.f}}), rows({{5.f, 0.f}})};
  // Segment 0 -> previous 1 -> the one before 0; segment 1 -> previous 0 -> none.
  const std::vector<std::vector<int>> links = {{1, 0}, {-1, 0}};
  const Features t = temporal_pool(now, past, links);
  // Segment 0: distances |(1,0)-(3,0)| = 2 and |(1,0)-(5,0)| = 4: weights e^-0.2, e^-0.4 normalised.
  const double a = std::exp(-0.2), b = std::exp(-0.4), wa = a / (a + b);
  EXPECT_NEAR(t(0, 0), 1 + wa * 3 + (1 - wa) * 5, 1e-5);
  EXPECT_NEAR(t(0, 1), 0, 1e-6);
  // Segment 1: one correspondence, weight 1: (0, 1) + (0, 2).
  EXPECT_FLOAT_EQ(t(1, 0), 0.f);
  EXPECT_FLOAT_EQ(t(1, 1), 3.f);
  // No past frame: the features themselves.
  EXPECT_TRUE(temporal_pool(now, {}, {}).isApprox(now));
  EXPECT_THROW(temporal_pool(now, past, {{1, 0}}), Error);
  EXPECT_THROW(temporal_pool(now, {past[0]}, {{5, 0}}), Error);
}

TEST(Locus, CorrespondencesNeedBothFeatureAndPlace) {
  // The sensor moved 1 m forward: a current centroid c is at c + (1, 0, 0) in the previous frame.
  Eigen::Isometry3f to_prev = Eigen::Isometry3f::Identity();
  to_prev.translation() = Vector3f(1, 0, 0);
  const Features f = rows({{1.f, 0.f}, {0.f, 1.f}, {9.f, 9.f}});
  const std::vector<Vector3f> c = {{4, 0, 0}, {0, 4, 0}, {20, 0, 0}};
  const Features pf = rows({{1.1f, 0.f}, {0.f, 1.2f}, {0.f, 0.9f}, {9.f, 9.f}});
  const std::vector<Vector3f> pc = {{5.5f, 0, 0}, {1, 4.2f, 0}, {1.5f, 4, 0}, {40, 0, 0}};
  // 0: previous 0 is 0.5 m from (5, 0, 0) and nearest in feature. 1 (at (1, 4, 0) in the
  // previous frame): previous 2 (feature 0.1 away, 0.5 m) and 1 (0.2, 0.2 m) are candidates,
  // the nearer centroid wins. 2: the same feature as previous 3 but 19 m away: none.
  EXPECT_EQ(match_previous(f, c, pf, pc, to_prev), (std::vector<int>{0, 1, -1}));
  // Only the nearest feature considered: segment 1 gets previous 2.
  EXPECT_EQ(match_previous(f, c, pf, pc, to_prev, 1), (std::vector<int>{0, 2, -1}));
  // A radius of 0.3 m leaves segment 0 without a match.
  EXPECT_EQ(match_previous(f, c, pf, pc, to_prev, 5, 0.3), (std::vector<int>{-1, 1, -1}));
  EXPECT_THROW(match_previous(f, c, pf, {pc[0]}, to_prev), Error);
}

TEST(Locus, SecondOrderPoolingIsTheMaxOfOuterProducts) {
  const Features f = rows({{1.f, 2.f}, {3.f, -1.f}});
  const Features g = rows({{4.f, 0.f}, {1.f, 1.f}});
  // Outer products [[4, 0], [8, 0]] and [[3, 3], [-1, -1]]: elementwise max [[4, 3], [8, 0]].
  const Eigen::MatrixXf m = second_order_pool(f, g);
  EXPECT_EQ(m, (Eigen::MatrixXf(2, 2) << 4, 3, 8, 0).finished());
  // Invariant to the order of the segments.
  const Features f2 = rows({{3.f, -1.f}, {1.f, 2.f}}), g2 = rows({{1.f, 1.f}, {4.f, 0.f}});
  EXPECT_EQ(second_order_pool(f2, g2), m);
  EXPECT_THROW(second_order_pool(f, rows({{1.f, 1.f}})), Error);
}

TEST(Locus, PowerEuclideanAndTheNormalisedDescriptor) {
  // diag(4, 9)^0.5 = diag(2, 3).
  const Eigen::MatrixXf d = (Eigen::MatrixXf(2, 2) << 4, 0, 0, 9).finished();
  EXPECT_TRUE(power_euclidean(d, 0.5).isApprox((Eigen::MatrixXf(2, 2) << 2, 0, 0, 3).finished(), 1e-6f));
  // A symmetric positive definite matrix: the transform is its square root.
  const Eigen::MatrixXf a = (Eigen::MatrixXf(3, 3) << 5, 1, 0, 1, 4, 1, 0, 1, 3).finished();
  const Eigen::MatrixXf r = power_euclidean(a, 0.5);
  EXPECT_TRUE((r * r).isApprox(a, 1e-5f));
  EXPECT_TRUE(power_euclidean(a, 1.0).isApprox(a, 1e-5f));
  // The descriptor of diag(4, 9) (f = g = I rows): rows of diag(2, 3) normalised to the identity,
  // then the whole to norm 1: 1/sqrt 2 on the diagonal, row-major.
  const Features f = rows({{2.f, 0.f}, {0.f, 3.f}});
  const auto v = global_descriptor(f, f);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_NEAR(v[0], 1 / std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(v[1], 0, 1e-6);
  EXPECT_NEAR(v[2], 0, 1e-6);
  EXPECT_NEAR(v[3], 1 / std::sqrt(2.0), 1e-6);
  // Unit norm, and a 64-d feature gives the 4096-d descriptor.
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.f, 1.f);
  Features big(30, 64), pooled(30, 64);
  for (Eigen::Index i = 0; i < big.size(); ++i) big.data()[i] = n(rng), pooled.data()[i] = n(rng);
  const auto g = global_descriptor(big, pooled);
  ASSERT_EQ(g.size(), 4096u);
  double norm = 0;
  for (float x : g) norm += static_cast<double>(x) * x;
  EXPECT_NEAR(norm, 1.0, 1e-5);
}

TEST(Locus, SegmentsOfARealScan) {
  DSC_REQUIRE_SHARED_DATA();
  const PointCloud c = io::read_kitti_bin(dsc::test::shared_data() / "kitti" / "sequences" / "00" / "velodyne" / "000000.bin");
  const auto segs = segment_cloud(c);
  // Measured on KITTI 00/0 (124 668 points): the count is a regression value, the bounds what
  // a street scan must give (enough segments for the spatial pooling's k = 7, none of the ground).
  RecordProperty("segments", static_cast<int>(segs.size()));
  EXPECT_GT(segs.size(), 8u);
  EXPECT_LT(segs.size(), 400u);
  std::size_t voxels = 0;
  for (const auto& s : segs) {
    voxels += s.points.size();
    EXPECT_GE(s.points.size(), 20u);
    EXPECT_LE(s.points.size(), 10000u);
  }
  RecordProperty("voxels", static_cast<int>(voxels));
}

// ---------------------------------------------------------------------------------------------
// The segment network's input and the method.

namespace {

Segment make_segment(std::vector<Vector3f> pts) {
  Segment s;
  s.points = std::move(pts);
  for (const auto& p : s.points) s.centroid += p;
  s.centroid /= static_cast<float>(s.points.size());
  return s;
}

// An L-shaped wall corner with a post: no symmetry, so the principal axis and its sign are fixed.
std::vector<Vector3f> corner_points() {
  std::vector<Vector3f> p;
  for (int i = 0; i < 30; ++i)
    for (int k = 0; k < 10; ++k) p.push_back({0.13f * i, 0.f, 0.21f * k});
  for (int j = 1; j < 12; ++j)
    for (int k = 0; k < 10; ++k) p.push_back({0.f, 0.11f * j, 0.21f * k});
  for (int k = 0; k < 16; ++k) p.push_back({3.1f, 0.6f, 0.17f * k});
  return p;
}

}  // namespace

TEST(LocusMethod, SegmentInputOfAHandMadeLine) {
  // x = 0, 0.2, 0.4, 1.0 (mean 0.4, third moment > 0: the axis keeps +x): local x -0.4 .. 0.6,
  // cells of 0.2 m (the minimum), the grid centred on the middle 0.1: cells 5, 6, 7 and 10.
  const SegmentInput in = segment_input(make_segment({{0, 0, 0}, {0.2f, 0, 0}, {0.4f, 0, 0}, {1.0f, 0, 0}}));
  ASSERT_EQ(in.grid.size(), 16u * 16u * 8u);
  std::vector<int> xs;
  int row = -1;
  for (std::size_t k = 0; k < in.grid.size(); ++k) {
    if (in.grid[k] == 0.f) continue;
    EXPECT_EQ(in.grid[k], 1.f);
    EXPECT_LT(k, 256u);  // z layer 0
    const int y = static_cast<int>(k / 16) % 16;
    if (row < 0) row = y;
    EXPECT_EQ(y, row);
    xs.push_back(static_cast<int>(k % 16));
  }
  EXPECT_EQ(xs, (std::vector<int>{5, 6, 7, 10}));
  EXPECT_NEAR(in.extent[0], 1.0f, 1e-6f);
  EXPECT_EQ(in.extent[1], 0.f);
  EXPECT_EQ(in.extent[2], 0.f);
}

TEST(LocusMethod, SegmentInputIsInvariantToTurnsAndShifts) {
  // By construction: the grid lives in the segment's principal-axis frame.
  const SegmentInput a = segment_input(make_segment(corner_points()));
  for (const double deg : {37.0, -120.0, 179.0}) {
    const Eigen::Matrix3f r = Eigen::AngleAxisf(static_cast<float>(deg * M_PI / 180), Vector3f::UnitZ()).toRotationMatrix();
    std::vector<Vector3f> moved;
    for (const auto& p : corner_points()) moved.push_back(r * p + Vector3f(12.5f, -7.25f, 0.5f));
    const SegmentInput b = segment_input(make_segment(moved));
    int differ = 0;
    for (std::size_t k = 0; k < a.grid.size(); ++k) differ += a.grid[k] != b.grid[k];
    EXPECT_EQ(differ, 0) << deg;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.extent[i], b.extent[i], 1e-4f) << deg;
  }
}

TEST(LocusMethod, DescribesARealScanAndRefusesWhatItCannot) {
  DSC_REQUIRE_SHARED_DATA();
  const auto seq = dsc::test::shared_data() / "kitti" / "sequences" / "00" / "velodyne";
  const PointCloud c = io::read_kitti_bin(seq / "000000.bin");
  const LocusMethod m = LocusMethod::random_init(5);
  EXPECT_EQ(m.name(), "locus-sp");
  const Descriptor d = m.describe(c);
  ASSERT_EQ(d.values.size(), 4096u);
  ASSERT_EQ(d.aux, std::vector<float>{1.f});
  double n = 0;
  for (float v : d.values) n += static_cast<double>(v) * v;
  EXPECT_NEAR(n, 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(m.similarity(d, d), 0.0);
  // The points shuffled: the same descriptor (segments do not depend on the point order).
  PointCloud shuffled = c;
  std::mt19937 rng(11);
  std::shuffle(shuffled.points.begin(), shuffled.points.end(), rng);
  EXPECT_GT(m.similarity(d, m.describe(shuffled)), -1e-4);
  // Too few segments: no descriptor, which matches nothing, not even itself.
  const Descriptor e = m.describe(PointCloud{});
  EXPECT_EQ(e.aux, std::vector<float>{0.f});
  EXPECT_EQ(e.values.size(), 4096u);
  EXPECT_DOUBLE_EQ(m.similarity(e, e), -2.0);
  EXPECT_DOUBLE_EQ(m.similarity(d, e), -2.0);
  Descriptor foreign = d;
  foreign.values.resize(256);
  EXPECT_THROW(m.similarity(d, foreign), Error);
  // Weights that do not fit the configuration, and a bad configuration, are refused.
  auto t = m.tensors();
  t[4].data.pop_back();
  EXPECT_THROW(LocusMethod(m.config(), t), Error);
  LocusConfig bad;
  bad.grid_x = 10;
  EXPECT_THROW(LocusMethod::random_init(1, bad), Error);
}

TEST(LocusMethod, ModelFileRoundTripAndDamage) {
  const LocusMethod m = LocusMethod::random_init(9);
  const auto dir = std::filesystem::temp_directory_path() / ("dsc_locus_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "locus.dscm";
  m.save(path);
  const LocusMethod back = LocusMethod::load(path);
  ASSERT_EQ(back.tensors().size(), m.tensors().size());
  for (std::size_t i = 0; i < m.tensors().size(); ++i) EXPECT_EQ(back.tensors()[i].data, m.tensors()[i].data);
  const Segment s = make_segment(corner_points());
  EXPECT_TRUE(back.segment_features({segment_input(s)}).isApprox(m.segment_features({segment_input(s)})));
  // Truncated, flipped byte, missing: each a dsc::Error.
  std::string bytes = dsc::read_file(path);
  dsc::write_file_atomic(dir / "short.dscm", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(LocusMethod::load(dir / "short.dscm"), Error);
  bytes[bytes.size() / 2] ^= 0x20;
  dsc::write_file_atomic(dir / "flipped.dscm", bytes);
  EXPECT_THROW(LocusMethod::load(dir / "flipped.dscm"), Error);
  EXPECT_THROW(LocusMethod::load(dir / "missing.dscm"), Error);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Golden descriptors of a hand-made scene (ten boxes of different sizes on the ground): (1) an
// untrained network's (random_init(5)), (2) the shipped model's, whose constants belong to one
// model file (kGoldenModel: dsc::hex16(dsc::fnv1a(the file's bytes))); with another file that
// test is skipped, saying so. New constants:
//   build/tests/model/test_model --gtest_also_run_disabled_tests \
//       --gtest_filter='LocusGolden.DISABLED_PrintConstants'

namespace {

constexpr const char* kGoldenModel = "3ee8b4c6cfc8d078";
constexpr float kGoldenShipped[8] = {0.0117048966f, 0.0389631875f, 0.0383505113f, 0.00519373408f, 0.0366918333f, 0.0195179116f, -0.000703905243f, 0.028471414f};
constexpr double kGoldenShippedSums[2] = {17.5534324163, 17.7964621488};
constexpr float kGoldenRandom[8] = {0.0489515997f, 0.0417718627f, 0.0513079576f, 0.0517150871f, 0.00322986254f, -0.031008631f, 0.0204113331f, 0.0510284007f};
constexpr double kGoldenRandomSums[2] = {14.1852505152, 17.5361169484};

PointCloud golden_scene() {
  std::vector<std::array<float, 6>> boxes;
  for (int i = 0; i < 10; ++i) {
    const float a = 0.6f * static_cast<float>(i), r = 6.f + 1.7f * static_cast<float>(i);
    const float x = r * std::cos(a), y = r * std::sin(a), w = 0.4f + 0.15f * static_cast<float>(i % 4);
    boxes.push_back({x, y, -1.73f, x + w, y + 0.5f + 0.2f * static_cast<float>(i % 3), -0.8f + 0.3f * static_cast<float>(i % 5)});
  }
  return ground_and_boxes(boxes, 4);
}

std::vector<float> golden_of(const LocusMethod& m) { return m.describe(golden_scene()).values; }

}  // namespace

TEST(LocusGolden, SceneHasADescriptor) {
  const auto segs = segment_cloud(golden_scene());
  EXPECT_EQ(segs.size(), 10u);
  const Descriptor d = LocusMethod::random_init(5).describe(golden_scene());
  EXPECT_EQ(d.aux, std::vector<float>{1.f});
}

TEST(LocusGolden, UntrainedNetworkOnAHandMadeScene) { expect_locus_golden(golden_of(LocusMethod::random_init(5)), kGoldenRandom, kGoldenRandomSums); }

TEST(LocusGolden, ShippedModelOnAHandMadeScene) {
  DSC_REQUIRE_LOCUS_MODEL(kGoldenModel);
  expect_locus_golden(golden_of(LocusMethod::load(dsc::test::shipped_locus_model())), kGoldenShipped, kGoldenShippedSums);
}

TEST(LocusGolden, DISABLED_PrintConstants) {
  std::printf("constexpr const char* kGoldenModel = \"%s\";\n", dsc::test::shipped_locus_hash().c_str());
  print_locus_golden("kGoldenShipped", golden_of(LocusMethod::load(dsc::test::shipped_locus_model())));
  print_locus_golden("kGoldenRandom", golden_of(LocusMethod::random_init(5)));
}
