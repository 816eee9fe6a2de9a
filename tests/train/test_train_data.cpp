// Feature cache, tuples and augmentation on tiny hand-made data.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "dsc/train.hpp"
#include "test_data.hpp"

namespace {

using dsc::SegmentFeatures;
using namespace dsc::train;

constexpr double kPi = 3.14159265358979323846;

// A 4 x 2 segmentation with hand-placed valid nodes.
SegmentFeatures tiny_features(float shift) {
  SegmentFeatures f;
  f.num_sectors = 4;
  f.num_rings = 2;
  f.centroids.assign(24, 0.f);
  f.eigenvalues.assign(24, 0.f);
  f.counts.assign(8, 0);
  f.mask.assign(8, 0);
  f.max_z.assign(8, 0.f);
  for (int s = 0; s < 8; s += 2) {  // segments 0, 2, 4, 6 valid
    const auto u = static_cast<std::size_t>(s);
    f.mask[u] = 1;
    f.counts[u] = 10u + static_cast<std::uint32_t>(u);
    f.max_z[u] = shift - 1.5f + 0.125f * static_cast<float>(s);
    for (std::size_t k = 0; k < 3; ++k) {
      f.centroids[3 * u + k] = shift + static_cast<float>(s) + 0.25f * static_cast<float>(k);
      f.eigenvalues[3 * u + k] = 1.f / static_cast<float>(1 + k + u);
    }
  }
  return f;
}

// sectors x rings segments; every `every`-th is valid, segment i at azimuth first + i * step
// degrees on a circle of radius 10 m (z 0, eigenvalues 1).
SegmentFeatures circle_of_nodes(int sectors, int rings, std::size_t every, double first_deg, double step_deg) {
  SegmentFeatures f;
  f.num_sectors = sectors;
  f.num_rings = rings;
  const auto n = static_cast<std::size_t>(sectors * rings);
  f.centroids.assign(3 * n, 0.f);
  f.eigenvalues.assign(3 * n, 1.f);
  f.counts.assign(n, 0);
  f.mask.assign(n, 0);
  for (std::size_t i = 0; i < n; i += every) {
    const double az = (first_deg + step_deg * static_cast<double>(i)) * kPi / 180.0;
    f.mask[i] = 1;
    f.counts[i] = 20;
    f.centroids[3 * i] = static_cast<float>(10 * std::cos(az));
    f.centroids[3 * i + 1] = static_cast<float>(10 * std::sin(az));
  }
  return f;
}

SequenceFeatures line_sequence(const std::string& name, int n, double step) {
  SequenceFeatures seq;
  seq.name = name;
  for (int i = 0; i < n; ++i) {
    seq.frames.push_back(tiny_features(static_cast<float>(i)));
    seq.positions.emplace_back(step * i, 0.0);
    seq.times.push_back(0.1 * i);
  }
  return seq;
}

void expect_same(const SegmentFeatures& a, const SegmentFeatures& b) {
  EXPECT_EQ(a.num_sectors, b.num_sectors);
  EXPECT_EQ(a.num_rings, b.num_rings);
  EXPECT_EQ(a.mask, b.mask);
  EXPECT_EQ(a.centroids, b.centroids);
  EXPECT_EQ(a.eigenvalues, b.eigenvalues);
  EXPECT_EQ(a.counts, b.counts);
  EXPECT_EQ(a.max_z, b.max_z);
}

TEST(FeatureCache, RoundTripIsExact) {
  const auto dir = dsc::test::temp_dir("feature_cache");
  const SequenceFeatures seq = line_sequence("sim-09", 5, 1.0);
  const std::string key = "k1";
  save_features(dir / "a.dscf", seq, key);
  const SequenceFeatures back = load_features(dir / "a.dscf", key);
  ASSERT_EQ(back.size(), seq.size());
  EXPECT_EQ(back.name, "sim-09");
  for (std::size_t i = 0; i < seq.size(); ++i) {
    expect_same(back.frames[i], seq.frames[i]);
    EXPECT_EQ(back.positions[i], seq.positions[i]);
    EXPECT_EQ(back.times[i], seq.times[i]);
  }
  EXPECT_THROW(load_features(dir / "a.dscf", "other key"), dsc::Error);
}

TEST(FeatureCache, RejectsTruncatedAndForeignFiles) {
  const auto dir = dsc::test::temp_dir("feature_cache_bad");
  save_features(dir / "a.dscf", line_sequence("x", 3, 1.0), "k");
  std::string bytes = dsc::read_file(dir / "a.dscf");
  dsc::write_file_atomic(dir / "cut.dscf", bytes.substr(0, bytes.size() - 7));
  EXPECT_THROW(load_features(dir / "cut.dscf"), dsc::Error);
  dsc::write_file_atomic(dir / "junk.dscf", "not a feature file at all");
  EXPECT_THROW(load_features(dir / "junk.dscf"), dsc::Error);
  EXPECT_THROW(load_features(dir / "missing.dscf"), dsc::Error);
}

TEST(FeatureCache, KeyNamesSourceAndConfig) {
  dsc::FeatureConfig c;
  const std::string a = feature_cache_key("sim-09-seed1", c, 10);
  EXPECT_NE(a, feature_cache_key("sim-09-seed2", c, 10));
  EXPECT_NE(a, feature_cache_key("sim-09-seed1", c, 11));
  c.min_points = 6;
  EXPECT_NE(a, feature_cache_key("sim-09-seed1", c, 10));
  const auto p = feature_cache_path("/tmp/c", "sim/09 seed=1", a);
  EXPECT_EQ(p.parent_path(), "/tmp/c");
  EXPECT_EQ(p.extension(), ".dscf");
  EXPECT_EQ(p.filename().string().find('/'), std::string::npos);
}

// A frame source of four tiny clouds along x.
class LineSource : public dsc::FrameSource {
 public:
  LineSource() {
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
      P(0, 3) = 2.0 * i;
      traj_.camera_poses.push_back(P);
      traj_.times.push_back(0.1 * i);
    }
  }
  std::string name() const override { return "line"; }
  std::size_t size() const override { return 4; }
  dsc::PointCloud frame(std::size_t i) const override {
    ++calls;
    dsc::PointCloud c;
    for (int k = 0; k < 50; ++k)
      c.points.push_back({5.f + 0.01f * static_cast<float>(k), 1.f + static_cast<float>(i) + 0.02f * static_cast<float>(k % 7),
                          0.03f * static_cast<float>(k % 5), 0.f});
    return c;
  }
  const dsc::Trajectory& trajectory() const override { return traj_; }
  mutable std::atomic<int> calls{0};

 private:
  dsc::Trajectory traj_;
};

TEST(FeatureCache, CachedFeaturesComputesOnceThenReads) {
  const auto dir = dsc::test::temp_dir("feature_cache_src");
  LineSource src;
  dsc::FeatureConfig fc;
  const SequenceFeatures a = cached_features(src, "line-v1", fc, dir, 2);
  EXPECT_EQ(src.calls, 4);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_DOUBLE_EQ(a.positions[3].x(), 6.0);
  const SequenceFeatures b = cached_features(src, "line-v1", fc, dir, 2);
  EXPECT_EQ(src.calls, 4);  // no frame read again
  for (std::size_t i = 0; i < 4; ++i) {
    const SegmentFeatures direct = dsc::compute_segment_features(src.frame(i), fc);
    EXPECT_EQ(a.frames[i].mask, direct.mask);
    EXPECT_EQ(a.frames[i].centroids.size(), direct.centroids.size());
    for (std::size_t s = 0; s < direct.mask.size(); ++s)
      if (direct.mask[s])
        for (std::size_t k = 0; k < 3; ++k) {
          EXPECT_EQ(b.frames[i].centroids[3 * s + k], direct.centroids[3 * s + k]);
          EXPECT_EQ(b.frames[i].eigenvalues[3 * s + k], direct.eigenvalues[3 * s + k]);
        }
  }
}

TEST(Tuples, PositivesNegativesAndOther) {
  // Two sequences: "a" 60 frames 1 m apart with a revisit (frame 59 back at x = 0.5), "b" 80 frames.
  std::vector<SequenceFeatures> seqs{line_sequence("a", 60, 1.0), line_sequence("b", 80, 1.0)};
  seqs[0].positions[59] = {0.5, 0.0};
  TupleConfig c;
  c.num_positives = 2;
  c.num_negatives = 4;
  c.hard_negatives = 2;
  const TrainingSet set(&seqs, c);
  EXPECT_EQ(set.num_frames(), 140u);
  // Frame 0 of "a": positives are frames 1, 2 (1 m, 2 m) and the revisit 59 (0.5 m); not 3 (3 m).
  const auto& p0 = set.positives(0);
  EXPECT_EQ(std::set<std::size_t>(p0.begin(), p0.end()), (std::set<std::size_t>{1, 2, 59}));
  EXPECT_TRUE(set.is_positive({0, 0}, {0, 59}));
  EXPECT_FALSE(set.is_positive({0, 0}, {0, 0}));
  EXPECT_FALSE(set.is_negative({0, 10}, {0, 30}));  // exactly 20 m: not a negative
  EXPECT_TRUE(set.is_negative({0, 10}, {0, 31}));
  EXPECT_TRUE(set.is_negative({0, 10}, {1, 10}));   // other drive
  std::mt19937_64 rng(7);
  // Hard candidates: a non-negative (frame 5) is skipped, then 40 and 45 are taken.
  const Tuple t = set.make_tuple(0, {5, 40, 45, 50}, rng);
  EXPECT_EQ(t.query, (FrameRef{0, 0}));
  ASSERT_EQ(t.positives.size(), 2u);
  for (const auto& p : t.positives) EXPECT_TRUE(set.is_positive(t.query, p));
  ASSERT_EQ(t.negatives.size(), 4u);
  EXPECT_EQ(t.negatives[0], (FrameRef{0, 40}));
  EXPECT_EQ(t.negatives[1], (FrameRef{0, 45}));
  for (std::size_t i = 0; i < t.negatives.size(); ++i) {
    EXPECT_TRUE(set.is_negative(t.query, t.negatives[i]));
    for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(t.negatives[i] == t.negatives[j]);
    EXPECT_TRUE(set.is_negative(t.other, t.negatives[i]));
  }
  EXPECT_TRUE(set.is_negative(t.query, t.other));
  // Same rng seed, same tuple.
  std::mt19937_64 rng2(7);
  const Tuple u = set.make_tuple(0, {5, 40, 45, 50}, rng2);
  EXPECT_EQ(u.negatives, t.negatives);
  EXPECT_EQ(u.other, t.other);
}

TEST(Tuples, NearNegativesComeFromTheQuerysDriveTwentyToFiftyMetresAway) {
  // "a": 120 frames 1 m apart; "b" another drive. Query frame 60 of "a" (index 60).
  std::vector<SequenceFeatures> seqs{line_sequence("a", 120, 1.0), line_sequence("b", 80, 1.0)};
  TupleConfig c;
  c.num_positives = 1;
  c.num_negatives = 5;
  c.hard_negatives = 1;
  c.near_negatives = 3;
  const TrainingSet set(&seqs, c);
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    std::mt19937_64 rng(seed);
    const Tuple t = set.make_tuple(60, {0}, rng);  // hard: frame 0 (60 m away)
    ASSERT_EQ(t.negatives.size(), 5u);
    EXPECT_EQ(t.negatives[0], (FrameRef{0, 0}));
    for (std::size_t k = 1; k <= 3; ++k) {  // the near ones: frames 10..39 or 81..110
      EXPECT_EQ(t.negatives[k].seq, 0);
      const int gap = std::abs(t.negatives[k].frame - 60);
      EXPECT_GT(gap, 20) << seed;
      EXPECT_LE(gap, 50) << seed;
    }
    for (std::size_t i = 0; i < 5; ++i)
      for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(t.negatives[i] == t.negatives[j]);
  }
  // Too many special slots, or a range that ends inside the negative distance, is refused.
  TupleConfig bad = c;
  bad.near_negatives = 5;
  EXPECT_THROW(TrainingSet(&seqs, bad), dsc::Error);
  bad = c;
  bad.near_negative_max = 15.0;
  EXPECT_THROW(TrainingSet(&seqs, bad), dsc::Error);
  // Off (the default): the same tuples as before the option existed, i.e. the draw is unchanged.
  TupleConfig off = c;
  off.near_negatives = 0;
  TupleConfig off2 = off;
  off2.near_negative_max = 80.0;
  const TrainingSet s0(&seqs, off), s1(&seqs, off2);
  std::mt19937_64 r0(3), r1(3);
  EXPECT_EQ(s0.make_tuple(60, {0}, r0).negatives, s1.make_tuple(60, {0}, r1).negatives);
}

TEST(Tuples, GapExcludesNearbyFrames) {
  std::vector<SequenceFeatures> seqs{line_sequence("a", 40, 0.5)};
  TupleConfig c;
  c.min_positive_gap = 3;
  const TrainingSet set(&seqs, c);
  // Frame 10: frames within 3 m are 5..15; the gap drops 8..12.
  const auto& p = set.positives(10);
  EXPECT_EQ(std::set<std::size_t>(p.begin(), p.end()), (std::set<std::size_t>{5, 6, 7, 13, 14, 15}));
}

TEST(Tuples, JoinPassesKeepsPositionsAndTimes) {
  SequenceFeatures a = line_sequence("a", 5, 1.0), b = line_sequence("a-rev1", 5, 1.0);
  for (auto& t : b.times) t += 100.0;
  b.positions[2] = {2.0, 1.5};
  const SequenceFeatures j = join_passes({a, b}, "a+1rev");
  EXPECT_EQ(j.name, "a+1rev");
  ASSERT_EQ(j.size(), 10u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(j.positions[i], a.positions[i]);
    EXPECT_EQ(j.positions[5 + i], b.positions[i]);  // not shifted apart: the same place
    EXPECT_DOUBLE_EQ(j.times[i], a.times[i]);
    EXPECT_DOUBLE_EQ(j.times[5 + i], a.times[i] + 100.0);
    expect_same(j.frames[5 + i], b.frames[i]);
  }
  SequenceFeatures other = line_sequence("c", 2, 1.0);
  other.frames[0].num_rings = 3;
  EXPECT_THROW(join_passes({a, other}, "x"), dsc::Error);
  other = line_sequence("c", 2, 1.0);
  other.times.pop_back();
  EXPECT_THROW(join_passes({a, other}, "x"), dsc::Error);
  EXPECT_THROW(join_passes({}, "x"), dsc::Error);
}

TEST(Tuples, PositiveMinTimeLeavesOnlyOtherPasses) {
  // Pass A: 30 frames 1 m apart at 10 Hz; pass B: the same places 0.5 m to the side, 100 s later.
  // A third drive "far" without a revisit: no queries, but its frames are negatives.
  SequenceFeatures b = line_sequence("a-rev1", 30, 1.0);
  for (auto& t : b.times) t += 100.0;
  for (auto& p : b.positions) p.y() = 0.5;
  std::vector<SequenceFeatures> seqs{join_passes({line_sequence("a", 30, 1.0), b}, "a+1rev"),
                                     line_sequence("far", 30, 1.0)};
  TupleConfig c;
  c.positive_min_time_s = 30.0;
  c.num_negatives = 3;
  c.hard_negatives = 0;
  const TrainingSet set(&seqs, c);
  // Frame 10 of A: positives are B's frames within 3 m (x = 8..12 at y = 0.5), never A's 9, 11.
  const auto& p = set.positives(10);
  EXPECT_EQ(std::set<std::size_t>(p.begin(), p.end()), (std::set<std::size_t>{38, 39, 40, 41, 42}));
  const auto& pb = set.positives(40);  // and back
  EXPECT_EQ(std::set<std::size_t>(pb.begin(), pb.end()), (std::set<std::size_t>{8, 9, 10, 11, 12}));
  EXPECT_FALSE(set.is_positive({0, 10}, {0, 11}));  // 1 m but 0.1 s
  EXPECT_TRUE(set.is_positive({0, 10}, {0, 41}));
  // Every frame of both passes is a query, none of "far".
  EXPECT_EQ(set.queries().size(), 60u);
  for (std::size_t q : set.queries()) EXPECT_EQ(set.frame(q).seq, 0);
  // Negatives of A's frame 0 come from both passes (> 20 m) and the other drive.
  std::mt19937_64 rng(3);
  std::set<int> from_pass;
  for (int k = 0; k < 50; ++k) {
    const Tuple t = set.make_tuple(0, {}, rng);
    for (const auto& q : t.positives) EXPECT_GE(q.frame, 30);
    for (const auto& n : t.negatives) {
      EXPECT_TRUE(set.is_negative(t.query, n));
      from_pass.insert(n.seq == 1 ? 2 : n.frame / 30);
    }
  }
  EXPECT_EQ(from_pass, (std::set<int>{0, 1, 2}));
  // Without the time rule A's neighbours are positives again; a drive with no revisit at all
  // and the time rule has no query.
  c.positive_min_time_s = 0.0;
  const TrainingSet plain(&seqs, c);
  EXPECT_EQ(plain.positives(10).size(), 4u + 5u);
  c.positive_min_time_s = 30.0;
  std::vector<SequenceFeatures> lonely{line_sequence("far", 30, 1.0)};
  EXPECT_THROW(TrainingSet(&lonely, c), dsc::Error);
  c.positive_min_time_s = -1.0;
  EXPECT_THROW(TrainingSet(&seqs, c), dsc::Error);
}

TEST(Augment, RotationKeepsEigenvaluesAndRadii) {
  SegmentFeatures f = tiny_features(1.f);
  const SegmentFeatures orig = f;
  rotate_yaw(f, kPi / 2);
  for (std::size_t s = 0; s < 8; ++s) {
    EXPECT_NEAR(f.centroids[3 * s], -orig.centroids[3 * s + 1], 1e-5);
    EXPECT_NEAR(f.centroids[3 * s + 1], orig.centroids[3 * s], 1e-5);
    EXPECT_EQ(f.centroids[3 * s + 2], orig.centroids[3 * s + 2]);
  }
  EXPECT_EQ(f.eigenvalues, orig.eigenvalues);
  EXPECT_EQ(f.mask, orig.mask);
}

TEST(Augment, OcclusionDropsExactlyTheSector) {
  // Twelve valid nodes at azimuths 15, 45, ..., 345 degrees (radius 10).
  const SegmentFeatures f = circle_of_nodes(12, 1, 1, 15.0, 30.0);
  SegmentFeatures g = f;
  // Sector [100, 130) degrees holds only the node at 105 (index 3).
  EXPECT_EQ(occlude_sector(g, 100 * kPi / 180, kPi / 6), 1);
  for (std::size_t i = 0; i < 12; ++i) EXPECT_EQ(g.mask[i], i == 3 ? 0 : 1) << i;
  // A sector across 0: [340, 370) holds the node at 345 (index 11) only.
  g = f;
  EXPECT_EQ(occlude_sector(g, -20 * kPi / 180, kPi / 6), 1);
  EXPECT_EQ(g.mask[11], 0);
  EXPECT_EQ(g.num_valid(), 11);
  // A 90 degree sector [0, 90) holds 15, 45, 75.
  g = f;
  EXPECT_EQ(occlude_sector(g, 0.0, kPi / 2), 3);
  EXPECT_EQ(g.num_valid(), 9);
}

TEST(Augment, DeterministicFromTheSeed) {
  AugmentConfig c;
  c.occlusion_probability = 1.0;
  c.jitter_sigma = 0.05;
  SegmentFeatures a = tiny_features(2.f), b = tiny_features(2.f), d = tiny_features(2.f);
  const AugmentParams pa = augment(a, c, 123), pb = augment(b, c, 123), pd = augment(d, c, 124);
  EXPECT_EQ(a.centroids, b.centroids);
  EXPECT_EQ(a.mask, b.mask);
  EXPECT_EQ(pa.yaw, pb.yaw);
  EXPECT_EQ(pa.occlusion_start, pb.occlusion_start);
  EXPECT_NE(pa.yaw, pd.yaw);
  EXPECT_NE(a.centroids, d.centroids);
  EXPECT_TRUE(pa.occluded);
  EXPECT_GE(pa.yaw, -kPi);
  EXPECT_LT(pa.yaw, kPi);
  // Replaying the drawn parameters by hand gives the same mask (jitter off for the comparison).
  c.jitter_sigma = 0.0;
  SegmentFeatures e = tiny_features(2.f), h = tiny_features(2.f);
  const AugmentParams pe = augment(e, c, 99);
  rotate_yaw(h, pe.yaw);
  const int dropped = occlude_sector(h, pe.occlusion_start, kPi / 6);
  EXPECT_EQ(dropped, pe.dropped);
  EXPECT_EQ(h.mask, e.mask);
  EXPECT_EQ(h.centroids, e.centroids);
}

TEST(Augment, YawMaxBoundsTheDrawAndKeepsTheStream) {
  // The half-width scales the same uniform draw: the yaw at 15 degrees is the full-circle yaw
  // times 15/180 for the same seed, always inside [-15, 15) degrees, and the occlusion drawn
  // after it is unchanged.
  AugmentConfig full, narrow;
  full.occlusion_probability = narrow.occlusion_probability = 1.0;
  narrow.yaw_max_deg = 15.0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    SegmentFeatures a = tiny_features(2.f), b = tiny_features(2.f);
    const AugmentParams pf = augment(a, full, seed), pn = augment(b, narrow, seed);
    EXPECT_NEAR(pn.yaw, pf.yaw * 15.0 / 180.0, 1e-12);
    EXPECT_GE(pn.yaw, -kPi / 12);
    EXPECT_LT(pn.yaw, kPi / 12);
    EXPECT_EQ(pn.occlusion_start, pf.occlusion_start);
  }
}

TEST(Augment, SegmentDropoutClearsOnlyMaskBitsAndKeepsTheOtherDraws) {
  // 1000 valid nodes on a circle (every other of 2000 segments valid).
  const SegmentFeatures f = circle_of_nodes(100, 20, 2, 0.0, 0.17);
  // Rate 0 and rate 1 are exact; 0.3 drops a binomial share (sd 14.5 of 1000) of valid nodes only.
  SegmentFeatures g = f;
  EXPECT_EQ(drop_segments(g, 0.0, 7), 0);
  EXPECT_EQ(g.mask, f.mask);
  EXPECT_EQ(drop_segments(g, 1.0, 7), 1000);
  EXPECT_EQ(g.num_valid(), 0);
  g = f;
  const int dropped = drop_segments(g, 0.3, 7);
  EXPECT_GT(dropped, 300 - 60);
  EXPECT_LT(dropped, 300 + 60);
  EXPECT_EQ(g.num_valid(), 1000 - dropped);
  EXPECT_EQ(g.centroids, f.centroids);
  for (std::size_t i = 0; i < 2000; ++i) {
    if (g.mask[i]) {
      EXPECT_EQ(f.mask[i], 1) << i;
    }
  }
  SegmentFeatures h = f;
  EXPECT_EQ(drop_segments(h, 0.3, 7), dropped);  // the seed decides
  EXPECT_EQ(h.mask, g.mask);
  EXPECT_THROW(drop_segments(h, 1.5, 7), dsc::Error);

  // In augment(): the yaw and occlusion drawn with dropout on equal those with it off, and the
  // drawn rate lies in [0, dropout_max).
  AugmentConfig off, on;
  off.occlusion_probability = on.occlusion_probability = 1.0;
  on.dropout_probability = 1.0;
  on.dropout_max = 0.2;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    SegmentFeatures a = f, b = f;
    const AugmentParams po = augment(a, off, seed), pn = augment(b, on, seed);
    EXPECT_EQ(pn.yaw, po.yaw);
    EXPECT_EQ(pn.occlusion_start, po.occlusion_start);
    EXPECT_EQ(po.dropout_rate, 0.0);
    EXPECT_GE(pn.dropout_rate, 0.0);
    EXPECT_LT(pn.dropout_rate, 0.2);
    EXPECT_GE(pn.dropped, po.dropped);
    EXPECT_EQ(a.centroids, b.centroids);
    for (std::size_t i = 0; i < 2000; ++i) {
      if (b.mask[i]) {
        EXPECT_EQ(a.mask[i], 1) << i;  // dropout only removes nodes from the occluded scan
      }
    }
  }
}

TEST(Ablation, YawInvariantFeaturesIgnoreRotation) {
  SegmentFeatures a = tiny_features(1.f), b = tiny_features(1.f);
  rotate_yaw(b, 1.234);
  apply_ablation(a, FeatureAblation::YawInvariant);
  apply_ablation(b, FeatureAblation::YawInvariant);
  for (std::size_t i = 0; i < a.centroids.size(); ++i) EXPECT_NEAR(a.centroids[i], b.centroids[i], 1e-5);
  // (x, y, z) = (1, 1.25, 1.5) of segment 0 becomes (sqrt(1 + 1.5625), 0, 1.5).
  EXPECT_NEAR(a.centroids[0], std::sqrt(2.5625), 1e-6);
  EXPECT_EQ(a.centroids[1], 0.f);
  EXPECT_EQ(a.centroids[2], 1.5f);
  SegmentFeatures c = tiny_features(1.f);
  apply_ablation(c, FeatureAblation::NoEigen);
  for (float e : c.eigenvalues) EXPECT_EQ(e, 1.f);
  EXPECT_EQ(c.centroids, tiny_features(1.f).centroids);
  EXPECT_THROW(feature_ablation_from_string("nope"), dsc::Error);
}

TEST(Augment, MixSeedSeparatesItsArguments) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t a = 0; a < 4; ++a)
    for (std::uint64_t b = 0; b < 4; ++b)
      for (std::uint64_t c = 0; c < 4; ++c) seen.insert(mix_seed(a, b, c));
  EXPECT_EQ(seen.size(), 64u);
  EXPECT_EQ(mix_seed(1, 2, 3, 4), mix_seed(1, 2, 3, 4));
}

}  // namespace
