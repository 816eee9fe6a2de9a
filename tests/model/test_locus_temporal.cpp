// Locus's temporal pooling ("locus"): segment correspondences between hand-made frames with a
// known relative pose, the chain over several previous frames, the pooled feature against the
// public code's formula, and a golden descriptor of the shipped model on a hand-made drive.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/locus.hpp"
#include "locus_golden.hpp"

using namespace dsc;
using namespace dsc::locus;
using Eigen::Vector3f;

namespace {

// The sensor pose of a previous frame in the current one: yaw (radians) and translation.
Eigen::Isometry3f pose(float yaw, const Vector3f& t) {
  Eigen::Isometry3f p = Eigen::Isometry3f::Identity();
  p.linear() = Eigen::AngleAxisf(yaw, Vector3f::UnitZ()).toRotationMatrix();
  p.translation() = t;
  return p;
}

// Eight segments 5 m apart along a street, one-hot features.
FrameSegments street() {
  FrameSegments f;
  f.features = Features::Identity(8, 8);
  for (int i = 0; i < 8; ++i) f.centroids.emplace_back(5.f * static_cast<float>(i), 3.f, 0.f);
  return f;
}

// `frame` seen from a sensor whose pose in frame's sensor frame is `p`: the segments in another
// order (row j is frame's segment order[j]), each centroid 0.3 m off and its feature perturbed.
FrameSegments seen_from(const FrameSegments& frame, const Eigen::Isometry3f& p, const std::vector<int>& order) {
  FrameSegments out;
  out.features = Features(static_cast<Eigen::Index>(order.size()), frame.features.cols());
  for (std::size_t j = 0; j < order.size(); ++j) {
    out.features.row(static_cast<Eigen::Index>(j)) = frame.features.row(order[j]) * 0.9f;
    out.centroids.push_back(p.inverse() * frame.centroids[order[j]] + Vector3f(0.3f, 0.f, 0.f));
  }
  return out;
}

// A flat ground at z = -1.73 (0.25 m grid over [x0, x0 + 60) x [-30, 30)) and ten boxes on it
// (surfaces on a 0.1 m lattice), all shifted by dx metres in x (multiples of 2 m keep the ground
// cells and the voxels on the same grid).
PointCloud boxes_scene(float dx) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-0.02f, 0.02f);
  PointCloud c;
  for (float x = -30; x < 30; x += 0.25f)
    for (float y = -30; y < 30; y += 0.25f) c.points.push_back({x + dx, y, -1.73f + u(rng), 0.f});
  for (int i = 0; i < 10; ++i) {
    const float a = 0.6f * static_cast<float>(i), r = 6.f + 1.7f * static_cast<float>(i);
    // x0 on 0.05 + a multiple of 0.1: the lattice keeps 0.05 m from every 0.2 m voxel boundary in
    // x, so the shifted copies cut the same voxels.
    const float x0 = 0.1f * std::floor(10 * r * std::cos(a)) + 0.05f, y0 = r * std::sin(a), w = 0.4f + 0.15f * static_cast<float>(i % 4);
    const float x1 = x0 + w, y1 = y0 + 0.5f + 0.2f * static_cast<float>(i % 3), z1 = -0.8f + 0.3f * static_cast<float>(i % 5);
    for (float x = x0; x <= x1 + 1e-4f; x += 0.1f)
      for (float y = y0; y <= y1 + 1e-4f; y += 0.1f)
        for (float z = -1.73f; z <= z1 + 1e-4f; z += 0.1f)
          if (x < x0 + 0.05f || x > x1 - 0.05f || y < y0 + 0.05f || y > y1 - 0.05f || z > z1 - 0.05f)
            c.points.push_back({x + dx, y, z, 0.f});
  }
  return c;
}

// The previous frame of boxes_scene(0) taken `back` metres behind: the world is static, so its
// points sit `back` metres further along x, and its pose in the current frame is -back along x.
PastFrame behind(float back) {
  PastFrame p{boxes_scene(back), Eigen::Matrix4d::Identity()};
  p.pose(0, 3) = -back;
  return p;
}

std::vector<float> expected(const LocusMethod& m, const PointCloud& cloud, float self_weight) {
  // (spatial + temporal) / 2 with temporal = (1 + self_weight) f: the formula of the public code
  // when every segment's chain ends in segments of the same feature (self_weight 1) or at once (0).
  const FrameSegments s = m.frame_segments(segment_cloud(cloud, m.config().segmentation));
  const Features spatial = spatial_pool(s.features, s.centroids, m.config().spatial_k, m.config().pooling_beta);
  return global_descriptor(s.features, (spatial + (1 + self_weight) * s.features) / 2, m.config().power_alpha);
}

void expect_close(const std::vector<float>& a, const std::vector<float>& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  float worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  EXPECT_LE(worst, tol);
}

}  // namespace

TEST(LocusTemporal, CorrespondencesFollowTheRelativePose) {
  const FrameSegments now = street();
  // The previous sensor stood 2 m behind, turned 90 degrees: its segments in another order.
  const Eigen::Isometry3f p = pose(static_cast<float>(M_PI / 2), Vector3f(-2, 0, 0));
  const std::vector<int> order = {3, 0, 1, 2, 7, 6, 5, 4};
  const FrameSegments prev = seen_from(now, p, order);
  // Segment s corresponds to the previous row j with order[j] == s.
  EXPECT_EQ(temporal_links(now, {prev}, {p}), (std::vector<std::vector<int>>{{1, 2, 3, 0, 7, 6, 5, 4}}));
  // The same frames without the pose (identity): every centroid lands metres from its segment.
  EXPECT_EQ(temporal_links(now, {prev}, {Eigen::Isometry3f::Identity()}),
            (std::vector<std::vector<int>>{std::vector<int>(8, -1)}));
}

TEST(LocusTemporal, TheChainComposesThePosesOfSeveralFrames) {
  const FrameSegments now = street();
  // Frame t-1 is 1.5 m behind frame t; frame t-2 another 1.5 m behind and turned 30 degrees.
  const Eigen::Isometry3f p1 = pose(0, Vector3f(-1.5f, 0, 0));
  const Eigen::Isometry3f p2 = p1 * pose(static_cast<float>(M_PI / 6), Vector3f(-1.5f, 0, 0));
  const std::vector<int> o1 = {7, 6, 5, 4, 3, 2, 1, 0}, o2 = {0, 2, 4, 6, 1, 3, 5, 7};
  // t-2's rows are in o2 order of the *current* segments: build it from `now` with its own pose.
  const FrameSegments f1 = seen_from(now, p1, o1), f2 = seen_from(now, p2, o2);
  const auto links = temporal_links(now, {f1, f2}, {p1, p2});
  ASSERT_EQ(links.size(), 2u);
  EXPECT_EQ(links[0], (std::vector<int>{7, 6, 5, 4, 3, 2, 1, 0}));
  // Row r of f1 is segment o1[r], found in f2 at the j with o2[j] == o1[r]. (The 0.3 m offsets of
  // both frames are in their own axes: at most 0.6 m apart, inside the 2 m radius.)
  std::vector<int> want(8);
  for (int r = 0; r < 8; ++r)
    for (int j = 0; j < 8; ++j)
      if (o2[j] == o1[r]) want[r] = j;
  EXPECT_EQ(links[1], want);
  // t-2 given t-1's pose: its centroids 1.5 m and a turn away from where t-1's segments put them.
  const auto wrong = temporal_links(now, {f1, f2}, {p1, p1});
  EXPECT_EQ(wrong[0], links[0]);
  EXPECT_NE(wrong[1], links[1]);
}

TEST(LocusTemporal, FramesWithTooFewSegmentsHaveNoCorrespondence) {
  const FrameSegments now = street();
  FrameSegments few;
  few.features = now.features.topRows(6);
  few.centroids.assign(now.centroids.begin(), now.centroids.begin() + 6);
  const Eigen::Isometry3f id = Eigen::Isometry3f::Identity();
  // 6 previous segments, fewer than min_segments = 7: none, although six sit where the current do.
  EXPECT_EQ(temporal_links(now, {few}, {id})[0], std::vector<int>(8, -1));
  TemporalConfig six;
  six.min_segments = 6;
  EXPECT_EQ(temporal_links(now, {few}, {id}, six)[0], (std::vector<int>{0, 1, 2, 3, 4, 5, -1, -1}));
  // And none from such a frame onwards: t-1 -> t-2 when t-1 has 6.
  EXPECT_EQ(temporal_links(now, {few, now}, {id, id})[1], std::vector<int>(6, -1));
  EXPECT_THROW(temporal_links(now, {few}, {}), Error);
  TemporalConfig bad;
  bad.radius = 0;
  EXPECT_THROW(temporal_links(now, {few}, {id}, bad), Error);
}

TEST(LocusTemporal, PooledFeatureIsThePublicCodesFormula) {
  const LocusTemporalMethod m(LocusMethod::random_init(5));
  EXPECT_EQ(m.name(), "locus");
  EXPECT_EQ(m.past_frames(), 3);
  const PointCloud scene = boxes_scene(0);
  ASSERT_EQ(segment_cloud(scene).size(), 10u);
  // No previous frame: the temporal feature is f itself, g = (spatial + f) / 2 -- not Locus-SP's g.
  const std::vector<float> alone = m.describe(scene).values;
  expect_close(alone, expected(m, scene, 0), 1e-6f);
  const std::vector<float> sp = LocusMethod::random_init(5).describe(scene).values;
  double diff = 0;
  for (std::size_t i = 0; i < sp.size(); ++i) diff += std::abs(sp[i] - alone[i]);
  EXPECT_GT(diff, 1e-2);
  // The same scan as its previous frame(s), pose identity: every segment corresponds to itself,
  // softmax weights summing to 1 over features equal to f: temporal = 2 f, however many frames.
  const PastFrame same{scene, Eigen::Matrix4d::Identity()};
  const std::vector<float> twice = expected(m, scene, 1);
  expect_close(m.describe_with_past(scene, {same}).values, twice, 1e-6f);
  expect_close(m.describe_with_past(scene, {same, same, same}).values, twice, 1e-6f);
  // The static scene from 2 and 4 m behind, with the true poses: every box found in both frames
  // (the chain s -> s -> s), and the descriptor is the stages' with those links.
  const auto& sc = m.config().segmentation;
  const FrameSegments now = m.frame_segments(segment_cloud(scene, sc));
  const std::vector<FrameSegments> before = {m.frame_segments(segment_cloud(behind(2).cloud, sc)),
                                             m.frame_segments(segment_cloud(behind(4).cloud, sc))};
  const std::vector<Eigen::Isometry3f> poses = {Eigen::Isometry3f(behind(2).pose.cast<float>()),
                                                Eigen::Isometry3f(behind(4).pose.cast<float>())};
  const auto links = temporal_links(now, before, poses);
  const std::vector<int> self = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_EQ(links, (std::vector<std::vector<int>>{self, self}));
  const Features temporal = temporal_pool(now.features, {before[0].features, before[1].features}, links);
  const Features spatial = spatial_pool(now.features, now.centroids, m.config().spatial_k, m.config().pooling_beta);
  const std::vector<float> moved = m.describe_with_past(scene, {behind(2), behind(4)}).values;
  expect_close(moved, global_descriptor(now.features, (spatial + temporal) / 2), 1e-6f);
  // (Not exactly the identical frames' descriptor: a box of a near-square footprint has an
  // ill-conditioned principal axis, so the rounding of the shifted points turns its grid.)
  // The frame 4 m behind said to be where the current one is: every segment 4 m off, beyond the
  // 2 m radius: no correspondence, as with no previous frame.
  PastFrame lost = behind(4);
  lost.pose.setIdentity();
  expect_close(m.describe_with_past(scene, {lost}).values, alone, 1e-6f);
  // Only the first temporal.frames are read.
  const LocusTemporalMethod one(LocusMethod::random_init(5), TemporalConfig{1, 5, 2.0, 7});
  expect_close(one.describe_with_past(scene, {lost, same}).values, alone, 1e-6f);
  PastFrame broken = same;
  broken.pose(0, 3) = std::nan("");
  EXPECT_THROW(m.describe_with_past(scene, {broken}), Error);
  EXPECT_THROW(LocusTemporalMethod(LocusMethod::random_init(5), TemporalConfig{-1, 5, 2.0, 7}), Error);
}

// ---------------------------------------------------------------------------------------------
// Golden descriptor of the shipped model (models/locus.dscm, kGoldenModel its FNV-1a) on the
// hand-made scene with two previous frames 2 and 4 m behind. New constants: run
//   build/tests/model/test_model --gtest_also_run_disabled_tests
//       --gtest_filter='LocusTemporalGolden.DISABLED_PrintConstants'
namespace {

constexpr const char* kGoldenModel = "3ee8b4c6cfc8d078";
constexpr float kGolden[8] = {0.0499892645f, -0.00176969776f, 0.00544603635f, 0.00138434255f, 0.0176945422f, 0.00876281131f, 0.00131581246f, -0.00378286093f};
constexpr double kGoldenSums[2] = {17.6991929822, 15.8485773588};

std::vector<float> golden_of(const LocusMethod& segments) {
  return LocusTemporalMethod(segments).describe_with_past(boxes_scene(0), {behind(2), behind(4)}).values;
}

}  // namespace

TEST(LocusTemporalGolden, ShippedModelOnAHandMadeDrive) {
  DSC_REQUIRE_LOCUS_MODEL(kGoldenModel);
  dsc::test::expect_locus_golden(golden_of(LocusMethod::load(dsc::test::shipped_locus_model())), kGolden, kGoldenSums);
}

TEST(LocusTemporalGolden, DISABLED_PrintConstants) {
  dsc::test::print_locus_golden("kGolden", golden_of(LocusMethod::load(dsc::test::shipped_locus_model())));
}
