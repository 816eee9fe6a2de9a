// Locus's trainer: the LibTorch network computes the plain forward's function, same-object pairs
// by the rule on hand-made segments, and what training refuses.
#include <gtest/gtest.h>

#include "dsc/error.hpp"
#include "dsc/locus_train.hpp"

using namespace dsc;
using namespace dsc::locus;

namespace {

Segment blob(Eigen::Vector3f at, int n, float step) {
  Segment s;
  for (int i = 0; i < n; ++i)
    s.points.push_back(at + Eigen::Vector3f(step * static_cast<float>(i % 5), 0.07f * static_cast<float>(i / 5),
                                            0.1f * static_cast<float>(i % 3)));
  for (const auto& p : s.points) s.centroid += p;
  s.centroid /= static_cast<float>(n);
  return s;
}

}  // namespace

TEST(LocusTrain, TorchForwardIsThePlainForward) {
  const LocusMethod m = LocusMethod::random_init(21);
  for (const int n : {25, 60}) {
    const SegmentInput in = segment_input(blob({1, 2, 0}, n, 0.15f));
    const auto t = torch_segment_feature(m, in);
    const Features f = m.segment_features({in});
    ASSERT_EQ(t.size(), 64u);
    for (int k = 0; k < 64; ++k) EXPECT_NEAR(t[k], f(0, k), 1e-5) << k;
  }
}

TEST(LocusTrain, SameObjectPairsByPlaceSizeAndTime) {
  SegmentSet set;
  const LocusConfig cfg;
  Eigen::Matrix4d id = Eigen::Matrix4d::Identity(), moved = Eigen::Matrix4d::Identity();
  moved(0, 3) = -2.0;  // frame 1's sensor 2 m behind: its segments at x + 2 are frame 0's at x
  // Frame 0: A (30 voxels) at (10, 0), B (30) at (0, 10). Frame 1: A at (12, 0) (the same place),
  // B' at (2, 10.8) (0.8 m off), C (100 voxels) at (2, -9.8) and D (30) at (12, 0.3) (A's
  // second-nearest). Frame 20: A again (too late).
  set.add_frame(0, {blob({10, 0, 0}, 30, 0.1f), blob({0, 10, 0}, 30, 0.1f)}, id, cfg);
  set.add_frame(1, {blob({12, 0, 0}, 30, 0.1f), blob({2, 10.8f, 0}, 30, 0.1f), blob({2, -9.8f, 0}, 100, 0.1f),
                    blob({12, 0.3f, 0}, 30, 0.1f)},
                moved, cfg);
  set.add_frame(20, {blob({10, 0, 0}, 30, 0.1f)}, id, cfg);
  ASSERT_EQ(set.size(), 7u);
  EXPECT_EQ(set.input(0).grid.size(), 16u * 16u * 8u);
  const auto pairs = same_object_pairs(set);
  EXPECT_EQ(pairs, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 2}}));
  // A wider radius takes B and B' too; a wider gap A in frame 20 (nearest to A in frame 0 and
  // to A in frame 1).
  PairConfig wide;
  wide.match_radius = 1.0;
  EXPECT_EQ(same_object_pairs(set, wide), (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 2}, {1, 3}}));
  wide.max_frame_gap = 20;
  EXPECT_EQ(same_object_pairs(set, wide),
            (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 2}, {1, 3}, {0, 6}, {2, 6}}));
  // Training needs a batch of distinct objects.
  LocusTrainConfig tc;
  tc.batch = 4;
  EXPECT_THROW(train_locus(tc, set, pairs, {}), Error);
}
