// Metrics against hand-computed values (scikit-learn's precision_recall_curve conventions) and
// against an independent brute-force path over thresholds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "dsc/error.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/atomic_file.hpp"
#include "test_data.hpp"

using namespace dsc::eval;

namespace {

void expect_vec(const std::vector<double>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << "index " << i;
}

// The second, deliberately naive path: for every distinct score t count TP/FP with score >= t.
struct Brute {
  double f1 = 0, threshold = 0, ep = 0;
};
Brute brute_force(const std::vector<double>& s, const std::vector<int>& l) {
  std::vector<double> t = s;
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  double pos = 0;
  for (int v : l) pos += v;
  Brute b;
  double p_at_top = 0, r_p100 = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    double tp = 0, fp = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s[i] >= t[k]) (l[i] ? tp : fp) += 1;
    const double p = tp / (tp + fp), r = tp / pos;
    const double f1 = p + r > 0 ? 2 * p * r / (p + r) : 0;
    if (f1 >= b.f1 && f1 > 0) {  // ascending thresholds: >= keeps the highest one
      b.f1 = f1;
      b.threshold = t[k];
    }
    if (k + 1 == t.size()) p_at_top = p;
    if (p == 1.0) r_p100 = std::max(r_p100, r);
  }
  b.ep = p_at_top < 1.0 ? p_at_top / 2 : (p_at_top + r_p100) / 2;
  return b;
}

}  // namespace

TEST(Metrics, HandComputedCurve) {
  const auto c = precision_recall_curve({0.9, 0.8, 0.7, 0.6}, {1, 0, 1, 0});
  expect_vec(c.precision, {0.5, 2.0 / 3.0, 0.5, 1.0, 1.0});
  expect_vec(c.recall, {1.0, 1.0, 0.5, 0.5, 0.0});
  expect_vec(c.thresholds, {0.6, 0.7, 0.8, 0.9});
  const auto m = pair_metrics(c);
  EXPECT_NEAR(m.f1_max, 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(m.f1_threshold, 0.7);
  EXPECT_NEAR(m.f1_precision, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.f1_recall, 1.0);
  EXPECT_DOUBLE_EQ(m.p_r0, 1.0);
  EXPECT_DOUBLE_EQ(m.r_p100, 0.5);
  EXPECT_DOUBLE_EQ(m.ep, 0.75);
  EXPECT_NEAR(m.average_precision, 0.5 + 0.5 * 2.0 / 3.0, 1e-12);  // sklearn: 0.8333
  EXPECT_NEAR(m.auc_trapezoid, 0.5 * (2.0 / 3.0 + 0.5) / 2 + 0.5, 1e-12);
  EXPECT_EQ(m.positives, 2u);
  EXPECT_EQ(m.negatives, 2u);
}

TEST(Metrics, TiesAreOneThreshold) {
  const auto c = precision_recall_curve({0.5, 0.5, 0.5, 0.2}, {1, 0, 1, 0});
  expect_vec(c.thresholds, {0.2, 0.5});
  expect_vec(c.precision, {0.5, 2.0 / 3.0, 1.0});
  expect_vec(c.recall, {1.0, 1.0, 0.0});
  const auto m = pair_metrics(c);
  EXPECT_NEAR(m.f1_max, 0.8, 1e-12);
  // P_R0 = 2/3 < 1, so R_P100 = 0.
  EXPECT_NEAR(m.p_r0, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.r_p100, 0.0);
  EXPECT_NEAR(m.ep, 1.0 / 3.0, 1e-12);
}

TEST(Metrics, EpWithTopNegativeIsHalfItsPrecision) {
  const auto m = pair_metrics({0.9, 0.8, 0.7}, {0, 1, 1});
  EXPECT_DOUBLE_EQ(m.p_r0, 0.0);
  EXPECT_DOUBLE_EQ(m.r_p100, 0.0);  // precision 1 is never reached at a real threshold anyway
  EXPECT_DOUBLE_EQ(m.ep, 0.0);
  EXPECT_NEAR(m.f1_max, 0.8, 1e-12);  // threshold 0.7: P 2/3, R 1
}

TEST(Metrics, RP100IsTheHighestRecallAtPrecisionOne) {
  // P/R: 0.9 -> 1, 1/3; 0.8 -> 1, 2/3; 0.7 -> 2/3, 2/3; 0.6 -> 3/4, 1; 0.5 -> 3/5, 1.
  const auto m = pair_metrics({0.9, 0.8, 0.7, 0.6, 0.5}, {1, 1, 0, 1, 0});
  EXPECT_DOUBLE_EQ(m.p_r0, 1.0);
  EXPECT_NEAR(m.r_p100, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m.ep, 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(m.f1_max, 2 * 0.75 / 1.75, 1e-12);
  EXPECT_DOUBLE_EQ(m.f1_threshold, 0.6);
}

TEST(Metrics, F1TiePrefersTheHighestThreshold) {
  // threshold 0.9: P 1 R 1/2 -> F1 2/3; threshold 0.7: P 1/2, R 1 -> 2/3.
  const auto m = pair_metrics({0.9, 0.8, 0.7, 0.6}, {1, 0, 0, 1});
  EXPECT_NEAR(m.f1_max, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.f1_threshold, 0.9);
}

TEST(Metrics, NoPositivesGivesRecallOneLikeSklearn) {
  const auto c = precision_recall_curve({0.3, 0.1}, {0, 0});
  expect_vec(c.recall, {1.0, 1.0, 0.0});
  expect_vec(c.precision, {0.0, 0.0, 1.0});
  EXPECT_DOUBLE_EQ(pair_metrics(c).f1_max, 0.0);
}

TEST(Metrics, MinusInfinityIsAllowedNaNIsNot) {
  const auto inf = -std::numeric_limits<double>::infinity();
  const auto m = pair_metrics({inf, 0.5, inf}, {1, 1, 0});
  EXPECT_NEAR(m.f1_max, 0.8, 1e-12);  // at -inf: P 2/3, R 1
  EXPECT_THROW(precision_recall_curve({std::nan(""), 0.5}, {1, 0}), dsc::Error);
  EXPECT_THROW(precision_recall_curve({0.5}, {1, 0}), dsc::Error);
  EXPECT_THROW(precision_recall_curve({}, {}), dsc::Error);
  EXPECT_THROW(precision_recall_curve({0.5}, {2}), dsc::Error);
}

TEST(Metrics, AgreesWithBruteForceOnRandomData) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 5 + static_cast<int>(rng() % 300);
    std::vector<double> s(n);
    std::vector<int> l(n);
    for (int i = 0; i < n; ++i) {
      l[i] = (rng() % 4 == 0) ? 1 : 0;
      // coarse scores: many ties; positives somewhat higher
      s[i] = std::round((l[i] ? 0.3 : 0.0) + static_cast<double>(rng() % 1000) / 1000.0 * (trial % 2 ? 10 : 100)) / 10.0;
    }
    l[0] = 1;
    const auto m = pair_metrics(s, l);
    const auto b = brute_force(s, l);
    EXPECT_NEAR(m.f1_max, b.f1, 1e-12) << "trial " << trial;
    EXPECT_DOUBLE_EQ(m.f1_threshold, b.threshold) << "trial " << trial;
    EXPECT_NEAR(m.ep, b.ep, 1e-12) << "trial " << trial;
  }
}

TEST(Metrics, ScoreLabelFileRoundTripAndBruteForceAgree) {
  const auto dir = dsc::test::temp_dir("score_label");
  std::mt19937 rng(3);
  std::vector<double> s(500);
  std::vector<int> l(500);
  for (std::size_t i = 0; i < s.size(); ++i) {
    l[i] = rng() % 10 == 0;
    s[i] = -static_cast<double>(rng() % 10000) / 7919.0 + (l[i] ? 0.4 : 0.0);
  }
  write_score_label(dir / "00.txt", s, l);
  std::vector<double> s2;
  std::vector<int> l2;
  read_score_label(dir / "00.txt", s2, l2);
  ASSERT_EQ(s2.size(), s.size());
  EXPECT_EQ(l2, l);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(s2[i], s[i], 1e-8 * std::abs(s[i]) + 1e-12);
  const auto m = pair_metrics(s2, l2);
  const auto b = brute_force(s2, l2);
  EXPECT_NEAR(m.f1_max, b.f1, 1e-12);
  EXPECT_NEAR(m.ep, b.ep, 1e-12);
  // Hand-made file.
  dsc::write_file_atomic(dir / "hand.txt", "0.9 1\n0.8 0\n\n0.7 1\n0.6 0\n");
  read_score_label(dir / "hand.txt", s2, l2);
  EXPECT_NEAR(pair_metrics(s2, l2).f1_max, 0.8, 1e-12);
  EXPECT_NEAR(brute_force(s2, l2).f1, 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(brute_force(s2, l2).ep, 0.75);
  dsc::write_file_atomic(dir / "bad.txt", "0.9 1\n0.8 x\n");
  EXPECT_THROW(read_score_label(dir / "bad.txt", s2, l2), dsc::Error);
}
