// The harness hands a method that reads previous frames (Method::past_frames() > 0, Locus) the
// frames before the one it describes, with their poses from the source's trajectory and the
// described frame's perturbation applied to the whole window.
#include <gtest/gtest.h>

#include <cmath>

#include "dsc/eval/harness.hpp"
#include "dsc/eval/perturb.hpp"
#include "fakes.hpp"

using namespace dsc::eval;

using dsc::test::FakeSource;

namespace {

// Describes what it was given: {number of past frames, x of the first past pose's translation,
// x of the first past frame's point}; describe() alone: {-1, 0, 0}.
class PastMethod : public dsc::Method {
 public:
  std::string name() const override { return "past"; }
  int past_frames() const override { return 2; }
  dsc::Descriptor describe(const dsc::PointCloud&) const override { return of({-1.f, 0.f, 0.f}); }
  dsc::Descriptor describe_with_past(const dsc::PointCloud&, const std::vector<dsc::PastFrame>& past) const override {
    if (past.empty()) return of({0.f, 0.f, 0.f});
    return of({static_cast<float>(past.size()), static_cast<float>(past[0].pose(0, 3)), past[0].cloud.points.at(0).x});
  }
  double similarity(const dsc::Descriptor&, const dsc::Descriptor&) const override { return 0; }

 private:
  static dsc::Descriptor of(std::vector<float> v) {
    dsc::Descriptor d;
    d.rows = 1;
    d.cols = static_cast<std::uint32_t>(v.size());
    d.values = v;
    d.key = v;
    return d;
  }
};

}  // namespace

TEST(HarnessPast, TheMethodGetsThePreviousFramesAndTheirPoses) {
  FakeSource source(6);  // frame i: its sensor at x = i, one point at (i, 0, 0)
  const std::vector<MethodEntry> methods = {{"past", std::make_shared<PastMethod>(), "p"}};
  DescribeOptions opt;
  opt.threads = 1;
  const auto d = describe_frames(source, "", methods, {0, 1, 4}, opt);
  // Frame 0: nothing before it. Frame 1: frame 0, 1 m behind. Frame 4: frames 3 and 2, the
  // nearest first: 3 is at x = -1 in frame 4's sensor frame.
  EXPECT_EQ(d[0][0].values, (std::vector<float>{0.f, 0.f, 0.f}));
  EXPECT_EQ(d[0][1].values, (std::vector<float>{1.f, -1.f, 0.f}));
  EXPECT_EQ(d[0][4].values, (std::vector<float>{2.f, -1.f, 3.f}));
  // Three described frames and their 0 + 1 + 2 previous ones read from the source.
  EXPECT_EQ(source.loads.load(), 6);
}

TEST(HarnessPast, PastFramesComeFromTheTrajectory) {
  FakeSource source({{0, 0}, {2, 1}, {5, 3}}, {0, 1, 2});
  const auto past = dsc::past_frames(source, 2, 5);  // only two exist
  ASSERT_EQ(past.size(), 2u);
  for (std::size_t n = 0; n < 2; ++n) {
    const Eigen::Matrix4d want = source.lidar_pose(2).inverse() * source.lidar_pose(1 - n);
    EXPECT_TRUE(past[n].pose.isApprox(want, 1e-12)) << n;
    EXPECT_EQ(past[n].cloud.points.at(0).x, source.frame(1 - n).points.at(0).x);
  }
  EXPECT_TRUE(dsc::past_frames(source, 2, 0).empty());
}

TEST(HarnessPast, ThePerturbationTurnsTheWholeWindow) {
  // A past frame 3 m behind and turned 20 degrees, with two points.
  dsc::PastFrame p;
  p.cloud.points = {{4.f, 1.f, 0.5f, 0.f}, {-2.f, 7.f, 1.f, 0.f}};
  const double a = 20 * M_PI / 180;
  p.pose(0, 0) = std::cos(a), p.pose(0, 1) = -std::sin(a), p.pose(1, 0) = std::sin(a), p.pose(1, 1) = std::cos(a);
  p.pose(0, 3) = -3;
  PerturbConfig rot;
  rot.rotate = true;
  rot.seed = 3;
  const std::size_t frame = 17;
  const double yaw = perturbation_yaw(rot, frame);
  ASSERT_GT(std::abs(yaw), 1e-3);
  const auto turned = perturb_past({p}, rot, frame);
  ASSERT_EQ(turned.size(), 1u);
  ASSERT_EQ(turned[0].cloud.points.size(), 2u);
  // The past points as the turned sensor sees them, carried by the turned pose, land where the
  // turn puts the unturned points carried by the unturned pose: R (T q) = (R T R^T) (R q).
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& q = p.cloud.points[i];
    const auto& t = turned[0].cloud.points[i];
    const Eigen::Vector3d want = r * (p.pose * Eigen::Vector4d(q.x, q.y, q.z, 1)).head<3>();
    const Eigen::Vector3d got = (turned[0].pose * Eigen::Vector4d(t.x, t.y, t.z, 1)).head<3>();
    EXPECT_LT((want - got).norm(), 1e-5) << i;
  }
  // Without a perturbation the window is as given.
  const auto same = perturb_past({p}, PerturbConfig{}, frame);
  EXPECT_TRUE(same[0].pose.isApprox(p.pose));
  EXPECT_EQ(same[0].cloud.points[1].y, 7.f);
}
