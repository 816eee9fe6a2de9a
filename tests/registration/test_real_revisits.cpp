// Verification (initial pose search + ICP + acceptance, dsc::verify_scans) on real KITTI scans of
// ../shared/data: a real reverse revisit, real scans metres apart along the road turned by any
// yaw (what a descriptor's wrong yaw or a reverse pass gives ICP), and real negatives. Judged by
// the relative pose against KITTI's ground truth (LiDAR poses Tr^-1 P Tr), in the ground plane.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dsc/io.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/registration.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

fs::path kitti() { return dsc::test::shared_data() / "kitti"; }

std::string bin_name(int frame) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d.bin", frame);
  return b;
}

// The LiDAR poses of a KITTI folder (poses.txt and calib.txt's Tr).
std::vector<Eigen::Matrix4d> lidar_poses(const fs::path& dir) {
  const dsc::Trajectory t = dsc::io::read_trajectory(dir);
  std::vector<Eigen::Matrix4d> out;
  for (const auto& P : t.camera_poses) out.push_back(t.Tr.inverse() * P * t.Tr);
  return out;
}

dsc::PreparedScan prepared(const fs::path& bin, double turn_rad = 0.0) {
  dsc::PointCloud c = dsc::io::read_kitti_bin(bin);
  const double cs = std::cos(turn_rad), sn = std::sin(turn_rad);
  for (auto& p : c.points) {
    const float x = p.x, y = p.y;
    p.x = float(cs * x - sn * y);
    p.y = float(sn * x + cs * y);
  }
  const dsc::RegistrationConfig cfg;
  return dsc::prepare_registration(dsc::prepare_scan(c, cfg), cfg);
}

}  // namespace

// KITTI 08, frame 1500 revisits frame 720 in the opposite direction (about 150 degrees turned,
// LiDARs 3.1 m apart, 81 s later). Verified from no initial guess at all, its pose lies within
// 1 m and 3 degrees of the ground truth in the ground plane (KITTI's height there is ~1 m off).
TEST(RealRevisits, KittiReverseRevisitIsVerified) {
  DSC_REQUIRE_SHARED_DATA();
  const fs::path dir = kitti() / "sequences" / "08";
  const auto q = prepared(dir / "velodyne" / "001500.bin"), m = prepared(dir / "velodyne" / "000720.bin");
  const auto L = lidar_poses(dir);
  const Eigen::Matrix4d truth = L[720].inverse() * L[1500];
  const dsc::RegistrationResult r = dsc::verify_scans(q, m);
  ASSERT_TRUE(r.accepted) << "fitness " << r.fitness << " rmse " << r.rmse << " constraint " << r.constraint
                          << " search " << r.search_score;
  const dsc::LoopPoseError e = dsc::loop_pose_error(truth, r.pose);
  EXPECT_LT(e.planar_m, 1.0);
  EXPECT_LT(e.yaw_deg, 3.0);
  EXPECT_GT(std::abs(std::atan2(r.pose(1, 0), r.pose(0, 0))), 2.5);  // turned around
}

// Real consecutive frames of KITTI 00, 2.6-10.3 m apart along the road, the query scan turned
// by 0, 30, 100 and 180 degrees about the sensor (a descriptor's yaw is never used): every pair
// is verified, at the same alignment whatever the turn (within 5 cm and 0.1 degrees), and that
// alignment is the right place and heading (within 1.5 m and 2 degrees of KITTI's ground truth:
// ICP started at the ground truth itself settles 0.5-1.2 m along the road from it on these
// scans, the scans' own optimum, so the overlap, not the ground truth, judges the last metre).
TEST(RealRevisits, OffsetsAndAnyYawAreRecovered) {
  DSC_REQUIRE_SHARED_DATA();
  const fs::path dir = kitti() / "consecutive" / "00_0000-0015";
  const auto L = lidar_poses(dir);
  const auto m = prepared(dir / "velodyne" / bin_name(0));
  for (int k : {3, 6, 9, 12}) {
    std::optional<Eigen::Matrix4d> unturned;
    for (double turn_deg : {0.0, 30.0, 100.0, 180.0}) {
      const double turn = turn_deg * M_PI / 180.0;
      const auto q = prepared(dir / "velodyne" / bin_name(k), turn);
      // The turned scan's points are R(turn) p: its pose in frame 0's is T_0k R(turn)^-1.
      const Eigen::Matrix4d truth = L[0].inverse() * L[std::size_t(k)] * dsc::yaw_pose(-turn);
      const dsc::RegistrationResult r = dsc::verify_scans(q, m);
      const dsc::LoopPoseError e = dsc::loop_pose_error(truth, r.pose);
      EXPECT_TRUE(r.accepted) << "frame " << k << " turned " << turn_deg << ": fitness " << r.fitness << " rmse "
                              << r.rmse << " constraint " << r.constraint << " search " << r.search_score;
      EXPECT_LT(e.planar_m, 1.5) << "frame " << k << " turned " << turn_deg;
      EXPECT_LT(e.yaw_deg, 2.0) << "frame " << k << " turned " << turn_deg;
      const Eigen::Matrix4d aligned = r.pose * dsc::yaw_pose(turn);  // the unturned scan's pose
      if (!unturned) {
        unturned = aligned;
        continue;
      }
      const dsc::LoopPoseError d = dsc::loop_pose_error(*unturned, aligned);
      EXPECT_LT(d.translation_m, 0.05) << "frame " << k << " turned " << turn_deg;
      EXPECT_LT(d.yaw_deg, 0.1) << "frame " << k << " turned " << turn_deg;
    }
  }
}

// Real scans of different places (KITTI 00 frames more than 58 m apart, and 08's two against
// 00's): no pair is accepted, whichever is the query.
TEST(RealRevisits, RealNegativesAreRejected) {
  DSC_REQUIRE_SHARED_DATA();
  const fs::path s00 = kitti() / "sequences" / "00" / "velodyne", s08 = kitti() / "sequences" / "08" / "velodyne";
  const std::vector<fs::path> scans{s00 / bin_name(0), s00 / bin_name(15), s00 / bin_name(94), s00 / bin_name(198),
                                    s08 / bin_name(720)};
  std::vector<dsc::PreparedScan> p;
  for (const auto& f : scans) p.push_back(prepared(f));
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (i == j || (i <= 1 && j <= 1)) continue;  // 0 and 15 are 13 m apart: the same street
      const dsc::RegistrationResult r = dsc::verify_scans(p[i], p[j]);
      EXPECT_FALSE(r.accepted) << scans[i] << " onto " << scans[j] << ": fitness " << r.fitness << " rmse " << r.rmse
                               << " constraint " << r.constraint;
    }
}
