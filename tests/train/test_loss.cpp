// The lazy quadruplet loss on hand-made descriptors (values worked out by hand below).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "dsc/error.hpp"
#include "loss.hpp"

namespace {

using namespace dsc::train;

// Tuple 1 (D = 2, alpha = 0.5, beta = 0.2):
//   q = (0, 0); positives p1 = (1, 0) |q-p1| = 1, p2 = (0, 0.5) |q-p2| = 0.5;
//   negatives n1 = (0.6, 0) |q-n1| = 0.6, n2 = (0, -2) |q-n2| = 2;
//   other n* = (0.6, 0.4): |n*-n1| = 0.4, |n*-n2| = sqrt(0.36 + 5.76) = sqrt(6.12) = 2.4739.
//   Closest positive d+ = 0.5:
//     first  = max(0.5 + 0.5 - 0.6, 0.5 + 0.5 - 2) = max(0.4, -1 -> 0) = 0.4
//     second = max(0.2 + 0.5 - 0.4, 0.2 + 0.5 - 2.4739) = max(0.3, 0) = 0.3      L = 0.7
//   Mean positive d+ = 0.75:  first = 1.25 - 0.6 = 0.65, second = 0.95 - 0.4 = 0.55, L = 1.2
//   First positive d+ = 1:    first = 1.5 - 0.6 = 0.9,   second = 1.2 - 0.4 = 0.8,   L = 1.7
//   Farthest positive d+ = 1 (p1), the same 1.7; with the positives swapped First gives the
//   closest (0.7) and Farthest still 1.7.
// Tuple 2: q = (0, 0), p = (0.1, 0) twice, n1 = (5, 0), n2 = (0, 5), n* = (-5, 0):
//   first = max(0.6 - 5, 0.6 - 5) -> 0; second: |n*-n1| = 10, |n*-n2| = sqrt(50) = 7.07 -> 0.
struct Case {
  torch::Tensor q, pos, neg, other;
};
Case hand_case() {
  Case c;
  c.q = torch::tensor({0.f, 0.f, 0.f, 0.f}).view({2, 2});
  c.pos = torch::tensor({1.f, 0.f, 0.f, 0.5f, 0.1f, 0.f, 0.1f, 0.f}).view({2, 2, 2});
  c.neg = torch::tensor({0.6f, 0.f, 0.f, -2.f, 5.f, 0.f, 0.f, 5.f}).view({2, 2, 2});
  c.other = torch::tensor({0.6f, 0.4f, -5.f, 0.f}).view({2, 2});
  return c;
}

TEST(LazyQuadrupletLoss, HandComputedValues) {
  const Case c = hand_case();
  LossConfig cfg;  // alpha 0.5, beta 0.2, closest positive
  auto l = lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg);
  ASSERT_EQ(l.sizes(), (std::vector<int64_t>{2}));
  EXPECT_NEAR(l[0].item<float>(), 0.7f, 1e-5);
  EXPECT_NEAR(l[1].item<float>(), 0.0f, 1e-6);
  cfg.positive = PositiveChoice::Mean;
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg)[0].item<float>(), 1.2f, 1e-5);
  cfg.positive = PositiveChoice::First;
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg)[0].item<float>(), 1.7f, 1e-5);
  cfg.positive = PositiveChoice::Farthest;
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg)[0].item<float>(), 1.7f, 1e-5);
  const torch::Tensor swapped = c.pos.flip({1});  // p1 <-> p2 in both tuples
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, swapped, c.neg, c.other, cfg)[0].item<float>(), 1.7f, 1e-5);
  cfg.positive = PositiveChoice::First;
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, swapped, c.neg, c.other, cfg)[0].item<float>(), 0.7f, 1e-5);
}

TEST(LazyQuadrupletLoss, MarginsEnterLinearly) {
  const Case c = hand_case();
  LossConfig cfg;
  cfg.alpha = 1.0;  // first = 1.0 + 0.5 - 0.6 = 0.9
  cfg.beta = 0.0;   // second = 0.5 - 0.4 = 0.1
  EXPECT_NEAR(lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg)[0].item<float>(), 1.0f, 1e-5);
}

TEST(LazyQuadrupletLoss, GradientsOnlyThroughActiveTerms) {
  Case c = hand_case();
  for (auto* t : {&c.q, &c.pos, &c.neg, &c.other}) t->set_requires_grad(true);
  LossConfig cfg;
  lazy_quadruplet_loss(c.q, c.pos, c.neg, c.other, cfg).sum().backward();
  // The inactive tuple 2 and the inactive positive p1 / negative n2 of tuple 1 get no gradient.
  EXPECT_EQ(c.pos.grad()[1].abs().sum().item<float>(), 0.f);
  EXPECT_EQ(c.pos.grad()[0][0].abs().sum().item<float>(), 0.f);
  EXPECT_EQ(c.neg.grad()[0][1].abs().sum().item<float>(), 0.f);
  EXPECT_EQ(c.other.grad()[1].abs().sum().item<float>(), 0.f);
  // d L / d p2: both terms pull p2 towards q: d|q-p2|/dp2 = (p2 - q)/|p2 - q| = (0, 1), twice.
  EXPECT_NEAR(c.pos.grad()[0][1][1].item<float>(), 2.f, 1e-5);
  EXPECT_TRUE(torch::isfinite(c.q.grad()).all().item<bool>());
}

TEST(LazyQuadrupletLoss, FiniteGradientAtZeroDistance) {
  auto q = torch::zeros({1, 3}, torch::requires_grad());
  auto pos = torch::zeros({1, 1, 3}, torch::requires_grad());
  auto neg = torch::zeros({1, 1, 3});
  auto other = torch::zeros({1, 3});
  lazy_quadruplet_loss(q, pos, neg, other, {}).sum().backward();
  EXPECT_TRUE(torch::isfinite(q.grad()).all().item<bool>());
  EXPECT_TRUE(torch::isfinite(pos.grad()).all().item<bool>());
}

TEST(LazyQuadrupletLoss, RejectsBadShapes) {
  EXPECT_THROW(lazy_quadruplet_loss(torch::zeros({2, 2}), torch::zeros({2, 2}), torch::zeros({2, 1, 2}),
                                    torch::zeros({2, 2}), {}),
               dsc::Error);
}

}  // namespace
