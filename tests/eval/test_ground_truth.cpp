// Pair generation (SSC's rule) on a hand-made trajectory, the 30 s rule, SSC pair files.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/ground_truth.hpp"
#include "test_data.hpp"
#ifdef DSC_HAVE_IO
#include "dsc/io.hpp"
#endif

using namespace dsc::eval;

namespace {

// Frames at camera (x, z); y (down) is ignored by the protocol.
dsc::Trajectory make_trajectory(const std::vector<std::pair<double, double>>& xz, std::vector<double> times) {
  dsc::Trajectory t;
  for (auto [x, z] : xz) {
    Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
    P(0, 3) = x;
    P(1, 3) = 5.0;  // must not matter
    P(2, 3) = z;
    t.camera_poses.push_back(P);
  }
  t.times = std::move(times);
  return t;
}

// Distances (a > b): (3,0) 1 m gap 3 -> positive; (5,0) 2.94 m gap 5 -> positive; (5,3) 2.94 m
// but gap 2 -> neither; (4,2) 1 m gap 2 -> neither; (2,1) exactly 20 m -> neither;
// negatives: (2,0) (3,2) (4,0) (4,1) (4,3) (5,2) (5,4).
dsc::Trajectory hand_made() {
  return make_trajectory({{0, 0}, {10, 0}, {30, 0}, {1, 0}, {31, 0}, {0.5, 2.9}}, {0, 10, 20, 30, 50, 70});
}

GroundTruthConfig small_gap() {
  GroundTruthConfig c;
  c.min_index_gap = 2;
  return c;
}

std::set<std::pair<unsigned, unsigned>> of_label(const std::vector<Pair>& pairs, int label) {
  std::set<std::pair<unsigned, unsigned>> s;
  for (const auto& p : pairs)
    if (p.label == label) s.insert({p.query, p.database});
  return s;
}

}  // namespace

TEST(GroundTruth, GeneratesExactlySscPairs) {
  const auto pairs = generate_pairs(hand_made(), small_gap());
  using S = std::set<std::pair<unsigned, unsigned>>;
  EXPECT_EQ(of_label(pairs, 1), (S{{3, 0}, {5, 0}}));
  EXPECT_EQ(of_label(pairs, 0), (S{{2, 0}, {3, 2}, {4, 0}, {4, 1}, {4, 3}, {5, 2}, {5, 4}}));
  EXPECT_EQ(pairs.size(), 9u);
}

TEST(GroundTruth, NegativeSamplingIsSeededAndUniformSubset) {
  auto cfg = small_gap();
  cfg.negatives_per_positive = 2;  // 4 of the 7 negatives
  const auto a = generate_pairs(hand_made(), cfg);
  const auto b = generate_pairs(hand_made(), cfg);
  EXPECT_EQ(a, b);
  EXPECT_EQ(count_pairs(a).positives, 2u);
  EXPECT_EQ(count_pairs(a).negatives, 4u);
  const auto all = of_label(generate_pairs(hand_made(), small_gap()), 0);
  for (auto p : of_label(a, 0)) EXPECT_TRUE(all.count(p));
  // Over many seeds every negative is drawn about 4/7 of the time.
  std::map<std::pair<unsigned, unsigned>, int> hits;
  for (std::uint64_t seed = 0; seed < 700; ++seed) {
    cfg.seed = seed;
    for (auto p : of_label(generate_pairs(hand_made(), cfg), 0)) hits[p]++;
  }
  EXPECT_EQ(hits.size(), 7u);
  for (auto& [p, n] : hits) EXPECT_NEAR(n, 400, 60) << p.first << " " << p.second;
}

TEST(GroundTruth, SubsetOfFramesKeepsOriginalIndices) {
  const auto pairs = generate_pairs(hand_made(), small_gap(), {0, 2, 3});
  using S = std::set<std::pair<unsigned, unsigned>>;
  EXPECT_EQ(of_label(pairs, 1), (S{{3, 0}}));
  EXPECT_EQ(of_label(pairs, 0), (S{{2, 0}, {3, 2}}));
  EXPECT_THROW(generate_pairs(hand_made(), small_gap(), {2, 0}), dsc::Error);
  EXPECT_THROW(generate_pairs(hand_made(), small_gap(), {0, 9}), dsc::Error);
}

TEST(GroundTruth, TimeRule) {
  const auto traj = hand_made();
  const auto pairs = generate_pairs(traj, small_gap());
  auto cfg = small_gap();
  TimeRuleStats st;
  // (3,0) is exactly 30 s apart: dropped (<= 30 s). Negatives <= 30 s: (2,0) (3,2) (4,3) (5,4).
  cfg.time_rule = TimeRule::All;
  auto kept = apply_time_rule(pairs, traj, cfg, &st);
  using S = std::set<std::pair<unsigned, unsigned>>;
  EXPECT_EQ(of_label(kept, 1), (S{{5, 0}}));
  EXPECT_EQ(of_label(kept, 0), (S{{4, 0}, {4, 1}, {5, 2}}));
  EXPECT_EQ(st.positives_dropped, 1u);
  EXPECT_EQ(st.negatives_dropped, 4u);
  cfg.time_rule = TimeRule::PositivesOnly;
  kept = apply_time_rule(pairs, traj, cfg, &st);
  EXPECT_EQ(count_pairs(kept).positives, 1u);
  EXPECT_EQ(count_pairs(kept).negatives, 7u);
  EXPECT_EQ(st.negatives_dropped, 0u);
  cfg.time_rule = TimeRule::None;
  EXPECT_EQ(apply_time_rule(pairs, traj, cfg).size(), pairs.size());
  // Without times the rule is an error.
  auto no_times = traj;
  no_times.times.clear();
  cfg.time_rule = TimeRule::All;
  EXPECT_THROW(apply_time_rule(pairs, no_times, cfg), dsc::Error);
  EXPECT_EQ(time_rule_from_string("positives"), TimeRule::PositivesOnly);
  EXPECT_THROW(time_rule_from_string("some"), dsc::Error);
}

TEST(GroundTruth, PairFileRoundTripAndErrors) {
  const auto dir = dsc::test::temp_dir("pairs");
  const auto pairs = generate_pairs(hand_made(), small_gap());
  write_pairs(dir / "p.txt", pairs);
  EXPECT_EQ(read_pairs(dir / "p.txt"), pairs);
  dsc::write_file_atomic(dir / "bad.txt", "000003 000000 1\n000004 000001\n");
  try {
    read_pairs(dir / "bad.txt");
    FAIL();
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos);
  }
  dsc::write_file_atomic(dir / "bad2.txt", "3 0 2\n");
  EXPECT_THROW(read_pairs(dir / "bad2.txt"), dsc::Error);
  EXPECT_THROW(read_pairs(dir / "absent.txt"), dsc::Error);
  EXPECT_EQ(frames_of(pairs), (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(restrict_pairs(pairs, {0, 3, 4}).size(), 3u);  // (3,0) (4,0) (4,3)
}

#ifdef DSC_HAVE_IO
TEST(GroundTruth, RealSscListsAndTheThirtySecondRule) {
  DSC_REQUIRE_SHARED_DATA();
  const auto root = dsc::test::shared_data() / "kitti";
  GroundTruthConfig cfg;
  {
    const auto pairs = read_pairs(root / "ssc_pairs/neg_100/02.txt");
    EXPECT_EQ(count_pairs(pairs).positives, 1684u);
    EXPECT_EQ(count_pairs(pairs).negatives, 168400u);
    const auto traj = dsc::io::read_trajectory(root / "sequences/02");
    for (const auto& p : pairs) {
      ASSERT_GT(p.query, p.database);
      const double d = ground_distance(traj, p.query, p.database);
      if (p.label == 1) {
        ASSERT_LT(d, 3.0);
      } else {
        ASSERT_GT(d, 20.0);
      }
    }
    TimeRuleStats st;
    apply_time_rule(pairs, traj, cfg, &st);
    EXPECT_EQ(st.positives_dropped, 0u);
    EXPECT_EQ(st.negatives_dropped, 16962u);  // protocol.md
  }
  {
    const auto pairs = read_pairs(root / "ssc_pairs/neg_100/07.txt");
    EXPECT_EQ(count_pairs(pairs).positives, 1833u);
    const auto traj = dsc::io::read_trajectory(root / "sequences/07");
    TimeRuleStats st;
    const auto kept = apply_time_rule(pairs, traj, cfg, &st);
    EXPECT_EQ(count_pairs(kept).positives, 1833u - 1353u);
    EXPECT_EQ(st.negatives_dropped, 72908u);
  }
}

TEST(GroundTruth, GeneratedPositivesMatchSscListsOn07) {
  DSC_REQUIRE_SHARED_DATA();
  const auto root = dsc::test::shared_data() / "kitti";
  const auto traj = dsc::io::read_trajectory(root / "sequences/07");
  GroundTruthConfig cfg;
  cfg.negatives_per_positive = 10;
  const auto gen = generate_pairs(traj, cfg);
  const auto ssc = read_pairs(root / "ssc_pairs/neg_10/07.txt");
  EXPECT_EQ(of_label(gen, 1), of_label(ssc, 1));
  EXPECT_EQ(count_pairs(gen).negatives, count_pairs(ssc).negatives);
  for (const auto& p : gen) {
    if (p.label == 0) {
      ASSERT_GT(ground_distance(traj, p.query, p.database), 20.0);
    }
  }
}
#endif
