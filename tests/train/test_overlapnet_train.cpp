// OverlapNet's trainer: the LibTorch network computes the plain forward's function (leg, delta
// head, correlation), a turned input is the input of the same scan seen by a turned sensor, a
// short run moves the loss, and what training refuses.
#include <gtest/gtest.h>

#include <cmath>

#include "dsc/error.hpp"
#include "dsc/overlapnet_train.hpp"
#include "dsc/splitmix64.hpp"

using namespace dsc;
using namespace dsc::overlapnet;

namespace {

// A room-like scan: points on a box of walls 8-20 m away and a floor, seen from `origin`.
PointCloud box_scan(const Eigen::Vector3d& origin, std::uint64_t seed, int n = 40000) {
  SplitMix64 rng(seed);
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * M_PI * rng.uniform() - M_PI, el = (-24 + 26 * rng.uniform()) * M_PI / 180;
    const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    double t = 1e9;
    for (int a = 0; a < 2; ++a) {
      const double wall = d[a] > 0 ? (a == 0 ? 20.0 : 8.0) : (a == 0 ? -12.0 : -10.0);
      if (std::abs(d[a]) > 1e-9) t = std::min(t, (wall - origin[a]) / d[a]);
    }
    if (d.z() < 0) t = std::min(t, (-1.7 - origin.z()) / d.z());
    const Eigen::Vector3d p = origin + t * d - origin;
    c.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                        static_cast<float>(rng.uniform())});
  }
  return c;
}

}  // namespace

TEST(OverlapNetTrain, TorchNetworkIsThePlainForward) {
  const OverlapNetMethod m = OverlapNetMethod::random_init(21);
  const auto& rc = m.config().range;
  const auto a = network_input(range_image(box_scan({0, 0, 0}, 1), rc), rc);
  const auto b = network_input(range_image(box_scan({2, 1, 0}, 2), rc), rc);
  const auto torch_out = torch_forward(m, a, b);
  const Features fa = m.leg(a), fb = m.leg(b);
  const double plain = m.overlap_head(fa, fb);
  EXPECT_NEAR(torch_out[0], plain, 1e-5);
  const auto corr = correlation(fa, fb);
  ASSERT_EQ(torch_out.size(), corr.size() + 1);
  double scale = 0;
  for (float v : corr) scale = std::max(scale, static_cast<double>(std::abs(v)));
  for (std::size_t s = 0; s < corr.size(); ++s) EXPECT_NEAR(torch_out[s + 1], corr[s], 1e-5 * scale) << s;
}

TEST(OverlapNetTrain, TurnedInputIsTheTurnedSensorsInput) {
  RangeConfig rc;
  const PointCloud scan = box_scan({0, 0, 0}, 3);
  // The sensor turned by 20 columns (8 degrees): its points turned by -8 degrees.
  PointCloud turned = scan;
  const double a = -2 * M_PI * 20 / 900;
  for (auto& p : turned.points) {
    const double x = p.x, y = p.y;
    p.x = static_cast<float>(std::cos(a) * x - std::sin(a) * y);
    p.y = static_cast<float>(std::sin(a) * x + std::cos(a) * y);
  }
  const auto expect = network_input(range_image(turned, rc), rc);
  const auto got = turned_input(range_image(scan, rc), rc, 20);
  ASSERT_EQ(expect.size(), got.size());
  // Pixels whose point falls into the same pixel both ways (all but those on column edges) agree.
  std::size_t same = 0, valid = 0;
  const std::size_t P = 64 * 900;
  for (std::size_t p = 0; p < P; ++p) {
    if (expect[p] < 0 || got[p] < 0) continue;
    ++valid;
    bool eq = std::abs(expect[p] - got[p]) < 1e-5f;
    for (int ch = 1; ch < 5; ++ch) eq = eq && std::abs(expect[ch * P + p] - got[ch * P + p]) < 1e-3f;
    same += eq;
  }
  EXPECT_GT(valid, 15000u);
  EXPECT_GT(static_cast<double>(same) / static_cast<double>(valid), 0.9);
}

TEST(OverlapNetTrain, ShortRunAndRefusals) {
  OverlapNetTrainConfig cfg;
  cfg.batch = 2;
  cfg.steps_per_checkpoint = 2;
  cfg.max_checkpoints = 2;
  cfg.threads = 1;
  ScanSet set;
  for (int i = 0; i < 6; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(1.5 * i, 0, 0);
    set.add(0, static_cast<std::uint32_t>(i), pose, range_image(box_scan(pose.translation(), 10 + i), cfg.network.range));
  }
  int validations = 0;
  const auto r = train_overlapnet(cfg, set, [&](const OverlapNetMethod&) { return static_cast<double>(validations++ == 1); });
  ASSERT_EQ(r.checkpoints.size(), 3u);  // the untrained network, then two rounds
  EXPECT_EQ(r.checkpoints[1].step, 2);
  EXPECT_EQ(r.checkpoints[2].step, 4);
  EXPECT_EQ(r.best, 1u);
  EXPECT_TRUE(std::isfinite(r.checkpoints[2].loss));
  EXPECT_GT(r.checkpoints[2].loss, 0.0);
  cfg.batch = 0;
  EXPECT_THROW(train_overlapnet(cfg, set, {}), Error);
  cfg.batch = 2;
  EXPECT_THROW(train_overlapnet(cfg, ScanSet{}, {}), Error);
}
