#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "dsc/database.hpp"
#include "dsc/error.hpp"
#include "dsc/frame_source.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/loop_pipeline.hpp"
#include "synthetic_scene.hpp"
#include "test_data.hpp"

namespace {

// A method on hand-made descriptors: values = key. Final: similarity = -L2 of keys. Re-ranking:
// similarity prefers the candidate whose values[0] is closest (a different order than the key's
// L2) and the yaw is values[1] of b minus values[1] of a.
class FakeMethod : public dsc::Method {
 public:
  explicit FakeMethod(bool final_key) : final_(final_key) {}
  std::string name() const override { return final_ ? "fake-final" : "fake-rerank"; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return {}; }
  double similarity(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    if (final_) return -std::sqrt(dsc::l2_squared(a.key.data(), b.key.data(), a.key.size()));
    return -std::fabs(a.values[0] - b.values[0]);
  }
  dsc::RetrievalTraits retrieval() const override { return {final_, 3}; }
  std::optional<double> relative_yaw(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    if (final_) return std::nullopt;
    return double(b.values[1] - a.values[1]);
  }

 private:
  bool final_;
};

// Two query keys (as DSC with two yaw hypotheses): the key and values, which stands for the key
// at the other heading. The map stores keys only; key distances are final.
class TwoKeyMethod : public dsc::Method {
 public:
  std::string name() const override { return "fake-two-keys"; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return {}; }
  double similarity(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    return -std::sqrt(std::min(dsc::l2_squared(a.key.data(), b.key.data(), a.key.size()),
                               dsc::l2_squared(a.values.data(), b.key.data(), a.key.size())));
  }
  std::vector<std::vector<float>> query_keys(const dsc::Descriptor& d) const override { return {d.key, d.values}; }
};

// As DSC: final keys, and the yaw from the descriptor's aux (here aux[0] is the heading).
class AuxYawMethod : public dsc::Method {
 public:
  std::string name() const override { return "fake-aux-yaw"; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return {}; }
  double similarity(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    return -std::sqrt(dsc::l2_squared(a.key.data(), b.key.data(), a.key.size()));
  }
  std::optional<double> relative_yaw(const dsc::Descriptor& a, const dsc::Descriptor& b) const override {
    if (a.aux.empty() || b.aux.empty()) return std::nullopt;
    return double(b.aux[0] - a.aux[0]);
  }
};

dsc::Descriptor desc(std::vector<float> key, std::vector<float> values = {}) {
  dsc::Descriptor d;
  d.rows = 1;
  d.cols = std::uint32_t(key.size());
  d.key = std::move(key);
  d.values = values.empty() ? d.key : std::move(values);
  return d;
}

Eigen::Matrix4d at(double x, double z) {
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  P(0, 3) = x;
  P(2, 3) = z;
  return P;
}

}  // namespace

// A drive out along x (1 m/s, one frame a second) and back: frame 100 + i revisits frame 99 - i.
TEST(LoopClosure, OutAndBackFindsTheRevisitsAndHonoursTheWindow) {
  auto method = std::make_shared<FakeMethod>(true);
  dsc::LoopClosureConfig cfg;
  cfg.threshold = 0.5;
  dsc::LoopClosure lc(method, cfg);
  std::vector<dsc::LoopMatch> reported;
  for (int i = 0; i < 200; ++i) {
    const double x = i < 100 ? i : 199 - i;
    auto m = lc.process(desc({float(x), 0.0f}), 1000 + i, double(i), at(x, 0));
    if (i < 30) {
      EXPECT_FALSE(m) << "frame " << i << " has no frame 30 s older";
    } else {
      ASSERT_TRUE(m);
      EXPECT_LE(m->match, 1000 + i - 30) << "the window excludes the last 30 s";
    }
    if (m && m->reported) reported.push_back(*m);
  }
  // On the way out every old-enough frame is >= 30 m away, far above the threshold.
  for (const auto& m : reported) {
    EXPECT_GE(m.query, 1100);
    EXPECT_EQ(m.match, 1000 + (1199 - m.query)) << m.query;  // x = 199 - i
    EXPECT_EQ(m.distance, 0.0);
    EXPECT_FALSE(m.yaw);
  }
  // Return leg: frame i (x = 199 - i) was passed at frame 199 - i, which is >= 30 s older only
  // for i >= 115: 85 frames, all correct.
  EXPECT_EQ(reported.size(), 85u);
  const dsc::LoopSummary s = lc.summary();
  EXPECT_EQ(s.frames, 200u);
  EXPECT_EQ(s.reported, 85u);
  EXPECT_EQ(s.correct, 85u);
  // Revisits (< 3 m, >= 30 s older): i = 114..199; frame 114's best (frame 84, 1 m) is correct
  // but above the threshold, so recall is 85/86 and the best F1 (1.0) needs threshold 1.
  EXPECT_EQ(s.revisits, 86u);
  EXPECT_DOUBLE_EQ(s.precision(), 1.0);
  EXPECT_DOUBLE_EQ(s.recall(), 85.0 / 86.0);
  EXPECT_DOUBLE_EQ(s.best_f1, 1.0);
  EXPECT_DOUBLE_EQ(s.best_threshold, 1.0);
}

TEST(LoopClosure, SummaryHandMade) {
  std::vector<dsc::LoopOutcome> o(5);
  o[0] = {0.1, true, true};
  o[1] = {0.2, false, false};
  o[2] = {0.3, true, true};
  o[3] = {std::numeric_limits<double>::infinity(), false, false};  // no candidate
  o[4] = {0.9, false, true};                                      // revisit missed
  const auto s = dsc::summarise_loops(o, 0.25);
  EXPECT_EQ(s.frames, 5u);
  EXPECT_EQ(s.revisits, 3u);
  EXPECT_EQ(s.reported, 2u);
  EXPECT_EQ(s.correct, 1u);
  EXPECT_DOUBLE_EQ(s.precision(), 0.5);
  EXPECT_DOUBLE_EQ(s.recall(), 1.0 / 3.0);
  // Thresholds: 0.1 -> P 1, R 1/3, F1 .5; 0.2 -> P .5 R 1/3 F1 .4; 0.3 -> P 2/3 R 2/3 F1 2/3.
  EXPECT_DOUBLE_EQ(s.best_threshold, 0.3);
  EXPECT_NEAR(s.best_f1, 2.0 / 3.0, 1e-12);
}

TEST(LoopClosure, RerankingMethodUsesSimilarityAndYaw) {
  auto method = std::make_shared<FakeMethod>(false);
  dsc::LoopClosure lc(method, {});
  // Keys: frame 0 nearest to the query's key, but frame 1's values[0] matches the query's.
  lc.process(desc({0.0f}, {5.0f, 10.0f}), 0, 0.0);
  lc.process(desc({1.0f}, {7.0f, 30.0f}), 1, 1.0);
  lc.process(desc({9.0f}, {7.0f, 0.0f}), 2, 2.0);  // candidate 3 of 3: key far away
  const auto m = lc.process(desc({0.1f}, {7.0f, 40.0f}), 3, 100.0);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->match, 1);  // among the 3 key candidates, the best by similarity (tie with 2: nearer key)
  EXPECT_DOUBLE_EQ(m->distance, 0.0);
  ASSERT_TRUE(m->yaw);
  EXPECT_DOUBLE_EQ(*m->yaw, -10.0);
}

TEST(LoopClosure, EveryQueryKeySearchesTheMap) {
  dsc::LoopClosure lc(std::make_shared<TwoKeyMethod>(), {});
  lc.process(desc({0.0f}, {100.0f}), 0, 0.0);
  lc.process(desc({5.0f}, {100.0f}), 1, 1.0);
  lc.process(desc({10.0f}, {100.0f}), 2, 2.0);
  // The key alone would find frame 2 (distance 10); the second key finds frame 1 at 0.25.
  const auto m = lc.process(desc({20.0f}, {5.25f}), 3, 100.0);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->match, 1);
  EXPECT_DOUBLE_EQ(m->distance, 0.25);
  // Here the key's nearest (frame 2 at 2) beats the second key's (frame 0 at 7).
  const auto n = lc.process(desc({12.0f}, {-7.0f}), 4, 200.0);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->match, 2);
  EXPECT_DOUBLE_EQ(n->distance, 2.0);
}

TEST(LoopClosure, ContinuesASavedMap) {
  auto method = std::make_shared<FakeMethod>(false);
  const auto path = dsc::test::temp_dir("loopmap") / "map.dscdb";
  {
    dsc::LoopClosure lc(method, {});
    for (int i = 0; i < 10; ++i) lc.process(desc({float(i)}, {float(i), float(i)}), i, double(i), at(i, 0));
    lc.database().save(path);
  }
  dsc::LoopClosure lc(method, {}, dsc::Database::load(path));
  EXPECT_EQ(lc.last_frame(), 9);
  EXPECT_EQ(lc.last_time(), 9.0);
  // Re-ranking works on loaded entries (their descriptors came back from the payload).
  const auto m = lc.process(desc({4.2f}, {4.0f, 1.0f}), 10, 100.0, at(4, 0));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->match, 4);
  EXPECT_DOUBLE_EQ(*m->yaw, 3.0);
  EXPECT_EQ(lc.summary().correct, 1u);  // poses were saved too
  // A map of another key dimension is refused.
  EXPECT_THROW(lc.process(desc({1.0f, 2.0f}), 11, 200.0), dsc::Error);
}

TEST(LoopClosure, DescriptorPayloadRoundTrip) {
  dsc::Descriptor d;
  d.rows = 2;
  d.cols = 3;
  d.values = {1, 2, 3, 4, 5, 6};
  d.aux = {7, 8};
  d.key = {0.5f, 0.25f};
  const auto back = dsc::unpack_descriptor(dsc::pack_descriptor(d), d.key.data(), d.key.size());
  EXPECT_EQ(back.rows, 2u);
  EXPECT_EQ(back.cols, 3u);
  EXPECT_EQ(back.values, d.values);
  EXPECT_EQ(back.aux, d.aux);
  EXPECT_EQ(back.key, d.key);
  EXPECT_THROW(dsc::unpack_descriptor({1, 2, 9, 0}, d.key.data(), 2), dsc::Error);
}

// Verification: three visits. Frame 0 sees street A, frame 1 (40 s later) street B, frame 2
// (80 s) street A again from 1.5 m further and 12 degrees turned. The descriptor ranks B first
// (its key is nearer); registration rejects B and accepts A with the known relative pose. The
// same holds on a map saved and loaded (the geometry travels in the payload).
TEST(LoopClosure, VerificationRejectsTheLookAlikeAndGivesThePose) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1), b = dsc::test::scene_points(2);
  const Eigen::Matrix4d query_pose = dsc::test::pose_xyz_yaw(1.5, 0.4, 0.0, 12.0 * M_PI / 180.0);
  auto method = std::make_shared<FakeMethod>(true);
  dsc::LoopClosureConfig cfg;
  cfg.verify = true;
  cfg.verify_candidates = 2;
  const auto path = dsc::test::temp_dir("loop_verify") / "map.dscdb";
  auto check = [&](const std::optional<dsc::LoopMatch>& m) {
    ASSERT_TRUE(m);
    EXPECT_TRUE(m->reported);
    EXPECT_EQ(m->match, 0);
    EXPECT_EQ(m->registrations, 2);  // B first (rejected), then A
    ASSERT_TRUE(m->registration);
    const Eigen::Matrix4d E = query_pose.inverse() * m->registration->pose;
    EXPECT_LT((E.topRightCorner<3, 1>().norm()), 0.05);
    EXPECT_GT(m->registration->fitness, 0.8);
  };
  {
    dsc::LoopClosure lc(method, cfg);
    EXPECT_FALSE(lc.process(desc({0.0f}), 0, 0.0, at(0, 0),
                            lc.prepare(dsc::test::scan_from(a, Eigen::Matrix4d::Identity(), 0.01, 1))));
    const auto m1 = lc.process(desc({0.9f}), 1, 40.0, at(500, 0),
                               lc.prepare(dsc::test::scan_from(b, Eigen::Matrix4d::Identity(), 0.01, 2)));
    ASSERT_TRUE(m1);  // frame 0 is a candidate, but street B is not street A
    EXPECT_FALSE(m1->reported);
    EXPECT_EQ(m1->registrations, 1);
    lc.database().save(path);
    // The query's pose as its camera pose (LoopClosureConfig::lidar_to_pose: the identity): the
    // summary judges the loop by it.
    const auto m = lc.process(desc({1.0f}), 2, 80.0, query_pose, lc.prepare(dsc::test::scan_from(a, query_pose, 0.01, 3)));
    check(m);
    EXPECT_EQ(lc.registrations(), 3u);
    EXPECT_EQ(lc.summary().correct, 1u);
  }
  dsc::LoopClosure loaded(method, cfg, dsc::Database::load(path));
  check(loaded.process(desc({1.0f}), 2, 80.0, at(1.5, 0), loaded.prepare(dsc::test::scan_from(a, query_pose, 0.01, 3))));
  // Without the query's geometry nothing is verified, so nothing is reported.
  const auto m = loaded.process(desc({1.0f}), 3, 90.0, at(1.5, 0));
  ASSERT_TRUE(m);
  EXPECT_FALSE(m->reported);
  EXPECT_EQ(m->registrations, 0);
  std::filesystem::remove_all(path.parent_path());
}

// The descriptor gate: only candidates within the threshold are registered. Frames 0-2 are
// street A (keys 0, 0.3, 0.9), frame 3 street B (key 0.55). Threshold 0.5: frame 1 (distance 0.3
// to frame 0) is registered and accepted; frame 2 (0.6 and 0.9 away) registers nothing and is not
// reported, although its geometry matches (without the gate it is accepted); frame 3 registers
// frames 1 and 2 (0.25, 0.35) and never frame 0 (0.55).
TEST(LoopClosure, GateRegistersOnlyCandidatesWithinTheThreshold) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1), b = dsc::test::scene_points(2);
  auto method = std::make_shared<FakeMethod>(true);
  auto run = [&](double threshold) {
    dsc::LoopClosureConfig cfg;
    cfg.verify = true;
    cfg.verify_candidates = 3;
    cfg.threshold = threshold;
    cfg.track_frames = 0;  // the descriptor's candidates alone
    dsc::LoopClosure lc(method, cfg);
    std::vector<std::optional<dsc::LoopMatch>> out;
    const float keys[] = {0.0f, 0.3f, 0.9f, 0.55f};
    for (int i = 0; i < 4; ++i) {
      const Eigen::Matrix4d pose = dsc::test::pose_xyz_yaw(0.4 * i, -0.2 * i, 0.0, 0.03 * i);
      const auto cloud = dsc::test::scan_from(i < 3 ? a : b, pose, 0.01, std::uint64_t(i + 1));
      out.push_back(lc.process(desc({keys[i]}), i, 40.0 * i, at(i < 3 ? 0.4 * i : 500.0, 0), lc.prepare(cloud)));
    }
    return std::make_pair(out, lc.registrations());
  };
  const auto [gated, gated_registrations] = run(0.5);
  ASSERT_TRUE(gated[1] && gated[2] && gated[3]);
  EXPECT_TRUE(gated[1]->reported);
  EXPECT_EQ(gated[1]->registrations, 1);
  EXPECT_EQ(gated[1]->match, 0);
  EXPECT_FALSE(gated[2]->reported);
  EXPECT_EQ(gated[2]->registrations, 0);
  EXPECT_TRUE(gated[2]->tried.empty());
  EXPECT_FALSE(gated[3]->reported);
  ASSERT_EQ(gated[3]->tried.size(), 2u);
  EXPECT_EQ(gated[3]->tried[0].frame, 1);
  EXPECT_EQ(gated[3]->tried[1].frame, 2);
  for (const auto& t : gated[3]->tried) EXPECT_LE(t.distance, 0.5);
  EXPECT_EQ(gated_registrations, 3u);
  // No gate: frame 2 is registered (against frame 1 first, 0.6 away) and accepted; frame 3
  // registers all three.
  const auto [open, open_registrations] = run(std::numeric_limits<double>::infinity());
  ASSERT_TRUE(open[2] && open[3]);
  EXPECT_TRUE(open[2]->reported);
  EXPECT_EQ(open[2]->match, 1);
  EXPECT_EQ(open[3]->registrations, 3);
  EXPECT_EQ(open_registrations, 5u);
}

// A reverse revisit: street A seen again 170 degrees turned and 1 m aside. The map keeps no
// descriptor of a final-key method, so the yaw part of the descriptor (aux) travels with the
// frame's geometry and gives the reported yaw estimate; verification needs none: its initial
// pose search recovers the pose with the descriptor's yaw, with a yaw turned around (a yaw
// signature matching the street end to end) and without any, also against a saved map.
TEST(LoopClosure, VerificationNeedsNoYawFromTheDescriptor) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1);
  const double heading = 170.0 * M_PI / 180.0;
  const Eigen::Matrix4d query_pose = dsc::test::pose_xyz_yaw(1.0, -0.6, 0.0, heading);
  auto method = std::make_shared<AuxYawMethod>();
  dsc::LoopClosureConfig cfg;
  cfg.verify = true;
  auto with_yaw = [](float key, double yaw) {
    dsc::Descriptor d = desc({key});
    d.aux = {float(yaw)};
    return d;
  };
  const auto path = dsc::test::temp_dir("loop_aux_yaw") / "map.dscdb";
  auto check = [&](const std::optional<dsc::LoopMatch>& m) {
    ASSERT_TRUE(m);
    ASSERT_TRUE(m->reported);
    const Eigen::Matrix4d E = query_pose.inverse() * m->registration->pose;
    EXPECT_LT((E.topRightCorner<3, 1>().norm()), 0.05);
    EXPECT_LT(std::fabs(std::atan2(E(1, 0), E(0, 0))), 0.5 * M_PI / 180.0);
    EXPECT_EQ(m->registrations, 1);
  };
  {
    dsc::LoopClosure lc(method, cfg);
    EXPECT_FALSE(lc.process(with_yaw(0.0f, 0.0), 0, 0.0, at(0, 0),
                            lc.prepare(dsc::test::scan_from(a, Eigen::Matrix4d::Identity(), 0.01, 1))));
    lc.database().save(path);
    const auto m = lc.process(with_yaw(0.1f, heading), 1, 80.0, at(1, 0), lc.prepare(dsc::test::scan_from(a, query_pose, 0.01, 3)));
    check(m);
    ASSERT_TRUE(m->yaw);
    EXPECT_NEAR(*m->yaw, -heading, 1e-5);  // the match's yaw in the query's frame, from the descriptors
  }
  for (const std::optional<double> yaw : {std::optional<double>(heading), std::optional<double>(heading - M_PI),
                                          std::optional<double>()}) {
    dsc::LoopClosure loaded(method, cfg, dsc::Database::load(path));
    const dsc::Descriptor d = yaw ? with_yaw(0.1f, *yaw) : desc({0.1f});
    const auto m = loaded.process(d, 1, 80.0, at(1, 0), loaded.prepare(dsc::test::scan_from(a, query_pose, 0.01, 3)));
    check(m);
    EXPECT_EQ(m->yaw.has_value(), yaw.has_value());
  }
  std::filesystem::remove_all(path.parent_path());
}

// Correctness is the pose: a loop whose estimated pose is 0.4 m / 1.5 degrees off the truth is
// correct, 0.6 m or 2.5 degrees off wrong, whatever the distance of the two places (here 9 m).
TEST(LoopClosure, LoopPoseErrorIsInTheGroundPlane) {
  const Eigen::Matrix4d truth = dsc::test::pose_xyz_yaw(9.0, 0.5, 0.2, 0.3);
  const Eigen::Matrix4d off = truth * dsc::test::pose_xyz_yaw(0.3, 0.4, 1.0, 1.5 * M_PI / 180.0);
  const dsc::LoopPoseError e = dsc::loop_pose_error(truth, off);
  EXPECT_NEAR(e.planar_m, 0.5, 1e-9);  // x-y of the error; its 1 m in height is KITTI's kind of error
  EXPECT_NEAR(e.translation_m, std::sqrt(0.25 + 1.0), 1e-9);
  EXPECT_NEAR(e.yaw_deg, 1.5, 1e-9);
}

// The cache of prepared map scans changes no result: a drive past streets A and B and back,
// with candidates registered against map frames again and again, gives the same loops, poses
// and fitness bit for bit with the cache off, with one slot (evicting all the time), with the
// default, and with the query scans made ready at their first candidate instead of in prepare().
TEST(LoopClosure, PreparedScanCacheChangesNothing) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const std::vector<std::vector<Eigen::Vector3d>> streets{dsc::test::scene_points(1), dsc::test::scene_points(2)};
  auto method = std::make_shared<FakeMethod>(true);
  std::vector<std::size_t> registrations;
  auto run = [&](std::size_t cache, bool worker_prepared = true) {
    dsc::LoopClosureConfig cfg;
    cfg.track_frames = 0;  // the counts below are the descriptor's candidates'
    cfg.verify = true;
    cfg.verify_candidates = 3;
    cfg.prepared_cache = cache;
    dsc::LoopClosure lc(method, cfg);
    std::vector<dsc::LoopMatch> out;
    for (int i = 0; i < 6; ++i) {
      // Frames 0, 1: streets A and B; then A, B, A, B again, each 40 s later, shifted a little.
      const Eigen::Matrix4d pose = dsc::test::pose_xyz_yaw(0.3 * i, 0.1 * i, 0.0, 0.02 * i);
      const dsc::PointCloud cloud = dsc::test::scan_from(streets[std::size_t(i % 2)], pose, 0.01, std::uint64_t(i + 1));
      // One key for all: the descriptor cannot tell the streets apart, registration must.
      dsc::FrameGeometry g = lc.prepare(cloud);
      EXPECT_FALSE(g.prepared.empty());  // made by prepare(), where the worker threads run it
      if (!worker_prepared) g.prepared = {};  // made at the frame's first candidate instead
      if (auto m = lc.process(desc({0.0f}), i, 40.0 * i, at(500.0 * (i % 2), 0), std::move(g))) out.push_back(*m);
    }
    registrations.push_back(lc.registrations());
    return out;
  };
  const auto ref = run(256);
  ASSERT_EQ(ref.size(), 5u);  // frames 1..5 have candidates
  for (std::size_t k = 1; k < ref.size(); ++k) EXPECT_TRUE(ref[k].reported) << "frame " << ref[k].query;
  EXPECT_EQ(registrations[0], 7u);  // frame 1 against A (rejected); 2..5: a wrong street first twice
  for (const auto& [cache, worker_prepared] : {std::pair{std::size_t(0), true}, std::pair{std::size_t(1), true},
                                               std::pair{std::size_t(256), false}}) {
    const auto other = run(cache, worker_prepared);
    ASSERT_EQ(other.size(), ref.size());
    for (std::size_t k = 0; k < ref.size(); ++k) {
      EXPECT_EQ(other[k].match, ref[k].match);
      EXPECT_EQ(other[k].reported, ref[k].reported);
      EXPECT_EQ(other[k].registration->pose, ref[k].registration->pose);
      EXPECT_EQ(other[k].registration->fitness, ref[k].registration->fitness);
      EXPECT_EQ(other[k].registration->information, ref[k].registration->information);
    }
  }
  EXPECT_EQ(registrations, std::vector<std::size_t>(4, registrations[0]));
}

// Looking ahead (as LoopPipeline::run does, two frames ahead) ranks a frame's candidates early and
// prepares their scans elsewhere: the same loops and registrations, bit for bit. The early ranking
// is reused where the frames that joined the map since are too recent to be candidates (frame
// 3), and not where one of them is (frame 4 then finds frame 3, its nearest key, not frame 2,
// the nearest when it was ranked; frame 2 finds frame 1 ranked too).
TEST(LoopClosure, LookingAheadChangesNothing) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const std::vector<std::vector<Eigen::Vector3d>> streets{dsc::test::scene_points(1), dsc::test::scene_points(2)};
  auto method = std::make_shared<FakeMethod>(true);
  const std::vector<float> keys{0.0f, 10.0f, 0.5f, 0.44f, 0.45f};
  const std::vector<double> times{0.0, 1.0, 40.0, 41.0, 80.0};
  auto run = [&](bool ahead, std::vector<std::size_t>& tasks) {
    dsc::LoopClosureConfig cfg;
    cfg.track_frames = 0;
    cfg.verify = true;
    cfg.verify_candidates = 2;
    dsc::LoopClosure lc(method, cfg);
    std::vector<dsc::FrameGeometry> g;
    for (int i = 0; i < 5; ++i) {
      const Eigen::Matrix4d pose = dsc::test::pose_xyz_yaw(0.3 * i, 0.1 * i, 0.0, 0.02 * i);
      g.push_back(lc.prepare(dsc::test::scan_from(streets[i == 1 ? 1 : 0], pose, 0.01, std::uint64_t(i + 1))));
    }
    std::size_t made = 0;
    const dsc::LoopClosure::Executor inline_run = [&](std::function<void()> task) {
      ++made;
      task();
    };
    std::vector<dsc::LoopMatch> out;
    for (int i = 0; i < 5; ++i) {
      if (auto m = lc.process(desc({keys[std::size_t(i)]}), i, times[std::size_t(i)], std::nullopt, g[std::size_t(i)]))
        out.push_back(*m);
      if (ahead && i + 2 < 5) {
        made = 0;
        lc.look_ahead(desc({keys[std::size_t(i + 2)]}), i + 2, times[std::size_t(i + 2)], inline_run);
        tasks.push_back(made);
      }
    }
    return out;
  };
  std::vector<std::size_t> none, tasks;
  const auto ref = run(false, none);
  const auto got = run(true, tasks);
  // Each look ahead prepares the one candidate not cached or being prepared yet: 0, then 1, then 2.
  EXPECT_EQ(tasks, (std::vector<std::size_t>{1, 1, 1}));
  ASSERT_EQ(ref.size(), 3u);  // frames 2, 3, 4
  ASSERT_EQ(got.size(), ref.size());
  EXPECT_EQ(ref[0].match, 0);
  EXPECT_EQ(ref[1].match, 0);
  EXPECT_EQ(ref[2].match, 3);
  for (std::size_t k = 0; k < ref.size(); ++k) {
    EXPECT_EQ(got[k].match, ref[k].match);
    EXPECT_EQ(got[k].reported, ref[k].reported);
    EXPECT_EQ(got[k].registrations, ref[k].registrations);
    ASSERT_TRUE(got[k].registration && ref[k].registration);
    EXPECT_EQ(got[k].registration->pose, ref[k].registration->pose);
    EXPECT_EQ(got[k].registration->information, ref[k].registration->information);
  }
}

// The map payload: descriptor and geometry round trip; a damaged sectioned payload is an error.
TEST(LoopClosure, EntryPayloadRoundTrip) {
  dsc::FrameGeometry g;
  g.scan = dsc::Scan::Random(3, 17);
  g.yaw = desc({1, 2, 3});
  const dsc::Descriptor d = desc({4, 5});
  const float key[2] = {4, 5};
  const auto p = dsc::pack_entry(&d, &g);
  const auto u = dsc::unpack_entry(p, key, 2);
  ASSERT_TRUE(u.descriptor && u.geometry);
  EXPECT_EQ(u.descriptor->values, d.values);
  EXPECT_EQ(u.geometry->scan, g.scan);
  EXPECT_EQ(u.geometry->yaw.values, g.yaw.values);
  EXPECT_EQ(u.geometry->yaw.key, g.yaw.key);
  EXPECT_FALSE(dsc::unpack_entry(dsc::pack_entry(nullptr, &g), key, 2).descriptor);
  EXPECT_FALSE(dsc::unpack_entry(dsc::pack_entry(&d, nullptr), key, 2).geometry);
  for (std::size_t cut = 1; cut < p.size(); cut += 7) {
    const std::vector<float> bad(p.begin(), p.begin() + std::ptrdiff_t(cut));
    EXPECT_THROW(dsc::unpack_entry(bad, key, 2), dsc::Error) << cut;
  }
}

// Loop tracking: street A driven again. Frame 3 revisits map frame 0 (its key nearest), frame 4
// revisits map frame 1 but its key is nearest to street B's frame 2 (a look-alike). With one
// candidate a frame and no tracking, frame 4 verifies B only and reports nothing; with tracking
// it verifies frame 0's neighbour in the map first (frame 1) and reports that loop, correct by
// its pose; B is not tried.
TEST(LoopClosure, TrackingVerifiesTheLastMatchsNeighboursFirst) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1), b = dsc::test::scene_points(2);
  auto method = std::make_shared<FakeMethod>(true);
  auto run = [&](int track_frames) {
    dsc::LoopClosureConfig cfg;
    cfg.verify = true;
    cfg.verify_candidates = 1;
    cfg.track_frames = track_frames;
    dsc::LoopClosure lc(method, cfg);
    const Eigen::Matrix4d p0 = dsc::test::pose_xyz_yaw(0, 0, 0, 0), p1 = dsc::test::pose_xyz_yaw(4, 0, 0, 0);
    EXPECT_FALSE(lc.process(desc({0.0f}), 0, 0.0, p0, lc.prepare(dsc::test::scan_from(a, p0, 0.01, 1))));
    lc.process(desc({1.0f}), 1, 1.0, p1, lc.prepare(dsc::test::scan_from(a, p1, 0.01, 2)));
    lc.process(desc({5.0f}), 2, 2.0, at(500, 0), lc.prepare(dsc::test::scan_from(b, Eigen::Matrix4d::Identity(), 0.01, 3)));
    const Eigen::Matrix4d q3 = dsc::test::pose_xyz_yaw(0.5, 0.3, 0, 0.05), q4 = dsc::test::pose_xyz_yaw(4.5, 0.3, 0, 0.05);
    const auto m3 = lc.process(desc({0.1f}), 3, 100.0, q3, lc.prepare(dsc::test::scan_from(a, q3, 0.01, 4)));
    EXPECT_TRUE(m3 && m3->reported && m3->match == 0);
    auto m4 = lc.process(desc({4.9f}), 4, 101.0, q4, lc.prepare(dsc::test::scan_from(a, q4, 0.01, 5)));
    return std::make_pair(m4, lc.summary());
  };
  const auto [off, off_summary] = run(0);
  ASSERT_TRUE(off);
  EXPECT_FALSE(off->reported);
  EXPECT_EQ(off->match, 2);
  ASSERT_EQ(off->tried.size(), 1u);
  const auto [on, on_summary] = run(5);
  ASSERT_TRUE(on);
  ASSERT_TRUE(on->reported);
  EXPECT_EQ(on->match, 1);
  EXPECT_EQ(on->registrations, 1);
  EXPECT_EQ(on_summary.correct, 2u);
  EXPECT_EQ(on_summary.wrong(), 0u);
  EXPECT_EQ(off_summary.correct, 1u);
}

// The pairwise consistency check: a drive along one street and a revisit 100 s later. The map's
// odometry and the revisit's are in frames of their own (E, D). The revisit's first three loops
// agree with each other; the fourth frame's odometry jumps 5 m, so its registration (right in the
// scans) disagrees with all three through the odometry and is dropped. Off, or with only one loop
// before it (the margin), it stands.
TEST(LoopClosure, ConsistencyDropsALoopThatDisagreesWithTheRecentOnes) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1);
  auto method = std::make_shared<FakeMethod>(true);
  const Eigen::Matrix4d E = dsc::test::pose_xyz_yaw(100, -40, 3, 0.7), D = dsc::test::pose_xyz_yaw(-7, 12, 0, -1.9);
  const Eigen::Matrix4d jump = dsc::test::pose_xyz_yaw(0, 5, 0, 0);
  auto run = [&](double consistency_seconds, int revisits) {
    dsc::LoopClosureConfig cfg;
    cfg.verify = true;
    cfg.verify_candidates = 1;
    cfg.track_frames = 0;
    cfg.consistency_seconds = consistency_seconds;
    dsc::LoopClosure lc(method, cfg);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Matrix4d p = dsc::test::pose_xyz_yaw(2.0 * i, 0, 0, 0);
      lc.process(desc({float(2 * i)}), i, double(i), p, lc.prepare(dsc::test::scan_from(a, p, 0.01, std::uint64_t(i + 1))),
                 E * p);
    }
    std::vector<std::optional<dsc::LoopMatch>> out;
    for (int i = 4 - revisits; i < 4; ++i) {
      const Eigen::Matrix4d q = dsc::test::pose_xyz_yaw(2.0 * i + 0.3, 0.2, 0, 0.03);
      const Eigen::Matrix4d odometry = i == 3 ? Eigen::Matrix4d(D * jump * q) : Eigen::Matrix4d(D * q);
      out.push_back(lc.process(desc({float(2 * i) + 0.1f}), 10 + i, 100.0 + i, q,
                               lc.prepare(dsc::test::scan_from(a, q, 0.01, std::uint64_t(20 + i))), odometry));
    }
    return std::make_pair(out, lc.inconsistent_registrations());
  };
  const auto [on, dropped] = run(10.0, 4);
  ASSERT_EQ(on.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(on[i] && on[i]->reported) << i;
    EXPECT_EQ(on[i]->match, i);
    EXPECT_TRUE(on[i]->tried.at(0).consistent);
  }
  ASSERT_TRUE(on[3]);
  EXPECT_FALSE(on[3]->reported);
  ASSERT_EQ(on[3]->tried.size(), 1u);
  EXPECT_TRUE(on[3]->tried[0].registration.accepted);
  EXPECT_FALSE(on[3]->tried[0].consistent);
  EXPECT_EQ(dropped, 1u);
  const auto [off, off_dropped] = run(0.0, 4);
  ASSERT_TRUE(off[3]);
  EXPECT_TRUE(off[3]->reported);
  EXPECT_EQ(off_dropped, 0u);
  // One loop before it: one disagreement is not 2 more than none.
  const auto [two, two_dropped] = run(10.0, 2);
  ASSERT_TRUE(two[1]);
  EXPECT_TRUE(two[1]->reported);
  EXPECT_EQ(two_dropped, 0u);
}

// Loop tracking from the predicted pose: after a loop, the tracked candidate of the next frame is
// registered from the pose the last loop predicts through the odometry (map and drive in odometry
// frames of their own), and lands on the true pose. Where the odometry misleads the prediction by
// 20 m, or where there is none, the pose search registers it instead.
TEST(LoopClosure, TrackedCandidateIsRegisteredFromThePredictedPose) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  const auto a = dsc::test::scene_points(1);
  auto method = std::make_shared<FakeMethod>(true);
  const Eigen::Matrix4d E = dsc::test::pose_xyz_yaw(100, -40, 3, 0.7), D = dsc::test::pose_xyz_yaw(-7, 12, 0, -1.9);
  const Eigen::Matrix4d q0 = dsc::test::pose_xyz_yaw(0.3, 0.2, 0, 0.03), q1 = dsc::test::pose_xyz_yaw(2.4, 0.1, 0, 0.05);
  enum class Odometry { Right, Misleading, None };
  auto run = [&](Odometry o) {
    dsc::LoopClosureConfig cfg;
    cfg.verify = true;
    cfg.verify_candidates = 1;
    cfg.consistency_seconds = 0.0;
    dsc::LoopClosure lc(method, cfg);
    auto odo = [&](const Eigen::Matrix4d& p) { return o == Odometry::None ? std::optional<Eigen::Matrix4d>() : p; };
    for (int i = 0; i < 3; ++i) {
      const Eigen::Matrix4d p = dsc::test::pose_xyz_yaw(2.0 * i, 0, 0, 0);
      lc.process(desc({float(2 * i)}), i, double(i), p, lc.prepare(dsc::test::scan_from(a, p, 0.01, std::uint64_t(i + 1))),
                 odo(E * p));
    }
    lc.process(desc({50.0f}), 3, 3.0, at(900, 0), std::nullopt, odo(at(900, 0)));  // no geometry: never verified
    const auto m0 = lc.process(desc({0.1f}), 10, 100.0, q0, lc.prepare(dsc::test::scan_from(a, q0, 0.01, 20)), odo(D * q0));
    EXPECT_TRUE(m0 && m0->reported && m0->match == 0);
    // Frame 11's descriptor points at the frame without geometry; tracking offers 1, 0.
    const Eigen::Matrix4d wrong = D * dsc::test::pose_xyz_yaw(0, 20, 0, 0) * q1;
    const auto m1 = lc.process(desc({50.0f}), 11, 101.0, q1, lc.prepare(dsc::test::scan_from(a, q1, 0.01, 21)),
                               o == Odometry::Misleading ? std::optional<Eigen::Matrix4d>(wrong) : odo(D * q1));
    return m1;
  };
  const Eigen::Matrix4d truth = dsc::true_loop_pose(dsc::test::pose_xyz_yaw(2, 0, 0, 0), q1, Eigen::Matrix4d::Identity());
  for (const Odometry o : {Odometry::Right, Odometry::Misleading, Odometry::None}) {
    const auto m = run(o);
    ASSERT_TRUE(m && m->reported) << int(o);
    EXPECT_EQ(m->match, 1);
    ASSERT_FALSE(m->tried.empty());
    EXPECT_EQ(m->tried[0].predicted, o == Odometry::Right) << int(o);
    EXPECT_EQ(m->registration->search_score == 0.0, o == Odometry::Right) << int(o);
    const dsc::LoopPoseError e = dsc::loop_pose_error(truth, m->registration->pose);
    EXPECT_LT(e.translation_m, 0.05) << int(o);
    EXPECT_LT(e.yaw_deg, 0.3) << int(o);
  }
}

namespace {

// Two streets driven alternately, one frame every 40 s, each pass shifted a little (as in
// PreparedScanCacheChangesNothing): a source of 21 frames, reported in steps of 8.
class TwoStreetsSource : public dsc::FrameSource {
 public:
  explicit TwoStreetsSource(double seconds_apart = 40.0) : streets_{dsc::test::scene_points(1), dsc::test::scene_points(2)} {
    for (std::size_t i = 0; i < 21; ++i) {
      traj_.camera_poses.push_back(at(500.0 * double(i % 2), 0.0));
      traj_.times.push_back(seconds_apart * double(i));
    }
  }
  std::string name() const override { return "two-streets"; }
  std::size_t size() const override { return traj_.size(); }
  dsc::PointCloud frame(std::size_t i) const override {
    const double k = double(i % 5);
    return dsc::test::scan_from(streets_[i % 2], dsc::test::pose_xyz_yaw(0.3 * k, 0.1 * k, 0.0, 0.02 * k), 0.01,
                                std::uint64_t(i + 1));
  }
  const dsc::Trajectory& trajectory() const override { return traj_; }

 private:
  std::vector<std::vector<Eigen::Vector3d>> streets_;
  dsc::Trajectory traj_;
};

// One key for every scan: the descriptor cannot tell the streets apart, registration must.
class OneKeyMethod : public FakeMethod {
 public:
  OneKeyMethod() : FakeMethod(true) {}
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return desc({0.0f}); }
};

}  // namespace

// run() describes and prepares frames ahead on worker threads while this one is verified, ranks
// the frame two ahead and prepares its candidates there, and verifies two candidates of a frame
// at once: its frames, loops, poses and registrations
// are those of process() frame by frame with one candidate after another, bit for bit.
TEST(LoopPipeline, RunIsProcessFrameByFrame) {
  if (!dsc::registration_available()) GTEST_SKIP() << "verification needs Open3D (DSC_WITH_OPEN3D)";
  // Frames 40 s apart (exclusion 30 s: the frame that joins between a look ahead and its frame is
  // a candidate, so the frame ranks again), and 0.1 s apart (exclusion 0.25 s: it is not, so the
  // frame reuses the early ranking).
  for (const auto& [apart, exclude] : {std::pair{40.0, 30.0}, std::pair{0.1, 0.25}}) {
    SCOPED_TRACE("frames " + std::to_string(apart) + " s apart");
    const TwoStreetsSource source(apart);
    const auto method = std::make_shared<OneKeyMethod>();
    dsc::LoopPipelineConfig cfg;
    cfg.threads = 2;  // progress every 8 frames
    cfg.closure.verify = true;
    cfg.closure.exclude_seconds = exclude;
    const auto frames = dsc::stream_plan(source, {});
    ASSERT_EQ(frames.size(), 21u);
    dsc::LoopPipeline one_by_one(method, cfg);
    cfg.closure.verify_threads = 2;
    dsc::LoopPipeline streamed(method, cfg);
    std::vector<dsc::LoopFrame> got;
    std::vector<std::size_t> progress;
    streamed.run(source, frames, [&](const dsc::LoopFrame& f) { got.push_back(f); },
                 [&](std::size_t done, std::size_t, const std::string&) { progress.push_back(done); });
    EXPECT_EQ(progress, (std::vector<std::size_t>{8, 16, 21}));
    ASSERT_EQ(got.size(), frames.size());
    std::size_t loops = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto& f = frames[i];
      const dsc::LoopFrame ref = one_by_one.process(source.frame(f.source_index), f.id, f.time, f.camera_pose);
      EXPECT_EQ(got[i].index, ref.index);
      ASSERT_EQ(got[i].match.has_value(), ref.match.has_value()) << "frame " << i;
      if (!ref.match) continue;
      EXPECT_EQ(got[i].match->match, ref.match->match);
      EXPECT_EQ(got[i].match->reported, ref.match->reported);
      EXPECT_EQ(got[i].match->registrations, ref.match->registrations);
      ASSERT_EQ(got[i].match->registration.has_value(), ref.match->registration.has_value());
      if (ref.match->registration) {
        EXPECT_EQ(got[i].match->registration->pose, ref.match->registration->pose);
      }
      loops += std::size_t(ref.match->reported);
    }
    EXPECT_GE(loops, 15u);  // frames 2 (3) .. 20 revisit their street; most verify at a candidate
    EXPECT_EQ(streamed.session_loops().size(), loops);
    EXPECT_EQ(streamed.closure().registrations(), one_by_one.closure().registrations());
    EXPECT_EQ(one_by_one.closure().speculative_registrations(), 0u);
    EXPECT_GT(streamed.closure().speculative_registrations(), 0u);  // a wrong street's candidate beside the right one
  }
}

namespace {

// A method that pools over its 2 previous frames: records how many it was given, and the pose of
// the previous one.
class PastCountingMethod : public OneKeyMethod {
 public:
  int past_frames() const override { return 2; }
  dsc::Descriptor describe_with_past(const dsc::PointCloud& cloud, const std::vector<dsc::PastFrame>& past) const override {
    const std::lock_guard<std::mutex> lock(mutex_);
    given.push_back(past.size());
    if (!past.empty()) previous_x.push_back(past[0].pose(0, 3));
    return describe(cloud);
  }
  mutable std::vector<std::size_t> given;
  mutable std::vector<double> previous_x;

 private:
  mutable std::mutex mutex_;
};

}  // namespace

// run() gives a method that pools over time the source's previous frames with their poses in the
// frame's sensor frame: none for the first frame, one for the second, then two.
TEST(LoopPipeline, RunGivesAPoolingMethodItsPreviousFrames) {
  const TwoStreetsSource source;
  const auto method = std::make_shared<PastCountingMethod>();
  dsc::LoopPipelineConfig cfg;
  cfg.threads = 2;
  dsc::LoopPipeline pipeline(method, cfg);
  pipeline.run(source, dsc::stream_plan(source, {}), {});
  auto given = method->given;
  std::sort(given.begin(), given.end());
  std::vector<std::size_t> want(21, 2);
  want[0] = 0;
  want[1] = 1;
  EXPECT_EQ(given, want);
  // Consecutive frames are 500 m apart along x (the source's calibration is the identity).
  ASSERT_EQ(method->previous_x.size(), 20u);
  for (double x : method->previous_x) EXPECT_DOUBLE_EQ(std::abs(x), 500.0);
}
