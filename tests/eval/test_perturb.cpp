// Perturbations: the per-frame draw is deterministic, in range, and does what it says.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "dsc/eval/perturb.hpp"

using namespace dsc::eval;

namespace {
constexpr double kPi = 3.14159265358979323846;

dsc::PointCloud ring(int n) {
  dsc::PointCloud c;
  for (int i = 0; i < n; ++i) {
    const double a = -kPi + (i + 0.25) * 2 * kPi / n;  // never on the 0.01-degree grid of the draws
    c.points.push_back({static_cast<float>(10 * std::cos(a)), static_cast<float>(10 * std::sin(a)), 1.5f, 0.25f});
  }
  return c;
}
}  // namespace

TEST(Perturb, DrawIsDeterministicInRangeAndVaries) {
  std::set<int> seen;
  for (std::uint64_t f = 0; f < 2000; ++f) {
    const int v = perturbation_draw(42, f);
    EXPECT_EQ(v, perturbation_draw(42, f));
    EXPECT_GE(v, -18000);
    EXPECT_LE(v, 18000);
    seen.insert(v);
  }
  EXPECT_GT(seen.size(), 1900u);
  EXPECT_NE(perturbation_draw(42, 5), perturbation_draw(43, 5));
}

TEST(Perturb, RotationIsTheDrawnYaw) {
  PerturbConfig cfg;
  cfg.rotate = true;
  cfg.seed = 9;
  const auto in = ring(360);
  for (std::uint64_t f : {0u, 1u, 77u}) {
    const auto out = perturb(in, cfg, f);
    ASSERT_EQ(out.size(), in.size());
    const double yaw = perturbation_yaw(cfg, f);
    EXPECT_DOUBLE_EQ(yaw, perturbation_draw(9, f) * kPi / 18000.0);
    for (std::size_t i = 0; i < in.size(); ++i) {
      const auto& p = in.points[i];
      EXPECT_NEAR(out.points[i].x, p.x * std::cos(yaw) - p.y * std::sin(yaw), 1e-4);
      EXPECT_NEAR(out.points[i].y, p.x * std::sin(yaw) + p.y * std::cos(yaw), 1e-4);
      EXPECT_EQ(out.points[i].z, p.z);
      EXPECT_EQ(out.points[i].intensity, p.intensity);
    }
    EXPECT_EQ(perturb(in, cfg, f).points[3].x, out.points[3].x);  // same scan every time
  }
}

TEST(Perturb, OcclusionDropsThirtyDegrees) {
  PerturbConfig cfg;
  cfg.occlude = true;
  cfg.seed = 1;
  const auto in = ring(3600);  // a point every 0.1 degree
  for (std::uint64_t f = 0; f < 50; ++f) {
    const auto out = perturb(in, cfg, f);
    EXPECT_EQ(in.size() - out.size(), 300u) << "frame " << f;
    const double lo = perturbation_draw(1, f) * kPi / 18000.0;
    for (const auto& p : out.points) {
      double a = std::atan2(p.y, p.x);
      if (a <= lo) a += 2 * kPi;
      EXPECT_FALSE(a > lo + 1e-5 && a < lo + kPi / 6 - 1e-5);
    }
  }
  // SSC's unwrapped variant removes less near +pi.
  cfg.wrap_occlusion = false;
  std::size_t less = 0;
  for (std::uint64_t f = 0; f < 200; ++f) less += (in.size() - perturb(in, cfg, f).size()) < 300u;
  EXPECT_GT(less, 0u);
  EXPECT_EQ(cfg.tag(), "occ-s1-nowrap");
  EXPECT_EQ(PerturbConfig{}.tag(), "none");
  PerturbConfig both;
  both.rotate = both.occlude = true;
  both.seed = 3;
  EXPECT_EQ(both.tag(), "rot-occ-s3");
  EXPECT_EQ(perturb(in, PerturbConfig{}, 4).size(), in.size());
}

TEST(Perturb, OcclusionKeepsLabelsParallel) {
  dsc::PointCloud c = ring(3600);
  for (std::size_t k = 0; k < c.size(); ++k) c.labels.push_back(static_cast<std::uint16_t>(k % 3 ? 40 : 50));
  PerturbConfig cfg;
  cfg.occlude = true;
  cfg.rotate = true;
  cfg.seed = 4;
  const auto out = perturb(c, cfg, 11);
  ASSERT_TRUE(out.labelled());
  ASSERT_LT(out.size(), c.size());
  // Each kept point still carries its own label: find it by its (rotated) position's index.
  const double yaw = perturbation_yaw(cfg, 11);
  for (std::size_t k = 0; k < out.size(); ++k) {
    double a = std::atan2(out.points[k].y, out.points[k].x) - yaw;
    a = std::remainder(a + kPi, 2 * kPi);  // ring(): angle -pi + (i + 0.25) * 2pi / n
    const auto i = static_cast<std::size_t>(std::lround(((a < 0 ? a + 2 * kPi : a) * 3600 / (2 * kPi)) - 0.25)) % 3600;
    ASSERT_EQ(out.labels[k], i % 3 ? 40 : 50) << k;
  }
}

TEST(Perturb, LabelNoiseAndConfusionAtTheirRates) {
  dsc::PointCloud c = ring(20000);
  c.labels.assign(c.size(), 50);  // building
  for (std::size_t k = 0; k < c.size(); k += 2) c.labels[k] = 72;  // terrain
  PerturbConfig cfg;
  cfg.label_confusion = 0.3;
  EXPECT_TRUE(cfg.active());
  EXPECT_EQ(cfg.tag(), "lab-n0-c0.3-s0");
  const auto out = perturb(c, cfg, 3);
  EXPECT_EQ(out.size(), c.size());
  EXPECT_EQ(out.points[7].x, c.points[7].x);  // geometry untouched
  std::size_t fence = 0, vegetation = 0, other = 0;
  for (auto l : out.labels) {
    fence += l == 51;
    vegetation += l == 70;
    other += l != 50 && l != 51 && l != 70 && l != 72;
  }
  EXPECT_NEAR(fence / 10000.0, 0.3, 0.02);       // building -> fence
  EXPECT_NEAR(vegetation / 10000.0, 0.3, 0.02);  // terrain -> vegetation
  EXPECT_EQ(other, 0u);
  EXPECT_EQ(perturb(c, cfg, 3).labels, out.labels);  // seeded per frame
  EXPECT_NE(perturb(c, cfg, 4).labels, out.labels);

  PerturbConfig noise;
  noise.label_noise = 0.2;
  EXPECT_EQ(noise.tag(), "lab-n0.2-c0-s0");
  const auto n = perturb(c, noise, 3);
  std::size_t changed = 0;
  std::set<std::uint16_t> classes;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (n.labels[k] != c.labels[k]) ++changed;
    classes.insert(n.labels[k]);
  }
  EXPECT_NEAR(changed / 20000.0, 0.2, 0.01);  // always another class
  EXPECT_EQ(classes.size(), 19u);              // every evaluation class is drawn
  EXPECT_EQ(confusion_partner(40), 48);
  EXPECT_EQ(confusion_partner(10), 0);
  // Unlabelled scans are left alone.
  const auto plain = perturb(ring(10), noise, 1);
  EXPECT_TRUE(plain.labels.empty());
}
