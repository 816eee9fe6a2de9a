// `dsc loop --load-db MAP` relocalises a later drive in the frame of an earlier one: one simulated
// world, one street driven twice (the second pass 0.8 m to the side, 0.5 m further along and
// turned 4 degrees, 120 s later). Pass 1 is rendered with its poses and saved as a map; pass 2 is
// rendered, its poses.txt deleted (it has nothing but its scans), and streamed against the map.
// Every pass-2 frame the map verifies must come out (--relocalised, TUM) at its true LiDAR pose in
// the map's frame, and most frames must be verified. The same drive as one sequence exercises the
// pose graph: drifting odometry, g2o, optimised trajectory.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dsc/io.hpp"
#include "dsc/pose_graph.hpp"
#include "dsc/sim/demo_trajectory.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 24;  // a pass
constexpr double kStep = 1.2;  // metres between frames (12 m/s at 10 Hz)

// LiDAR pose (x forward, z up) of frame k of pass `pass`.
Eigen::Matrix4d lidar_pose(int pass, int k) {
  Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
  const double yaw = pass == 0 ? 0.0 : 4.0 * M_PI / 180.0;
  L.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  L(0, 3) = kStep * k + (pass == 0 ? 0.0 : 0.5);
  L(1, 3) = pass == 0 ? 0.0 : 0.8;
  return L;
}

class LoopCli : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("dsc-loop-cli-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "drive");
    // The whole drive (both passes) as one trajectory: one world is built along it.
    const Eigen::Matrix4d Tr = dsc::sim::kitti_tr();
    std::vector<Eigen::Matrix4d> camera;
    std::vector<double> times;
    for (int pass = 0; pass < 2; ++pass)
      for (int k = 0; k < kFrames; ++k) {
        camera.push_back(Tr * lidar_pose(pass, k) * Tr.inverse());
        times.push_back(120.0 * pass + 0.1 * k);
      }
    dsc::io::write_poses(root_ / "drive" / "poses.txt", camera);
    dsc::io::write_times(root_ / "drive" / "times.txt", times);
    dsc::io::write_calib_tr(root_ / "drive" / "calib.txt", Tr);
  }
  void TearDown() override { if (!std::getenv("KEEP")) fs::remove_all(root_); }

  int run_dsc(const std::string& args) const {
    const std::string cmd = std::string("'") + DSC_BINARY + "' " + args + " >'" + (root_ / "log").string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    std::ifstream log(root_ / "log");
    std::stringstream s;
    s << log.rdbuf();
    last_log_ = s.str();
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  std::string q(const std::string& name) const { return "'" + (root_ / name).string() + "'"; }
  int render(int pass, const std::string& out) const {
    return run_dsc("simulate --poses " + q("drive/poses.txt") + " --times " + q("drive/times.txt") + " --calib " +
               q("drive/calib.txt") + " --sim-seed 3 --frames " + std::to_string(pass * kFrames) + ":" +
               std::to_string((pass + 1) * kFrames) + " --out " + q(out));
  }

  fs::path root_;
  mutable std::string last_log_;
};

TEST_F(LoopCli, SecondSessionIsRelocalisedInTheMapsFrame) {
  ASSERT_EQ(render(0, "pass1"), 0) << last_log_;
  ASSERT_EQ(render(1, "pass2"), 0) << last_log_;
  fs::remove(root_ / "pass2" / "poses.txt");  // the second session knows nothing of the map's frame

  ASSERT_EQ(run_dsc("loop --input " + q("pass1") + " --save-db " + q("map.dscdb") + " --out " + q("pass1.csv")), 0)
      << last_log_;
  ASSERT_EQ(run_dsc("loop --input " + q("pass2") + " --load-db " + q("map.dscdb") + " --out " + q("pass2.csv") +
                " --relocalised " + q("pass2.tum")),
            0)
      << last_log_;

  // pass2.csv: query_frame,match_frame,... one line per verified frame; pass2.tum: the same frames'
  // LiDAR poses in the map's frame, in the same order.
  std::ifstream csv(root_ / "pass2.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  ASSERT_EQ(line.rfind("query_frame,match_frame,", 0), 0u) << line;
  std::vector<long> query, match;
  while (std::getline(csv, line)) {
    std::stringstream s(line);
    long qf = 0, mf = 0;
    char comma = 0;
    s >> qf >> comma >> mf;
    query.push_back(qf);
    match.push_back(mf);
  }
  const dsc::TimedPoses relocalised = dsc::read_tum(root_ / "pass2.tum");
  ASSERT_EQ(relocalised.poses.size(), query.size());
  // Most of the second pass is verified against the map (the last frames look past its end).
  EXPECT_GE(query.size(), std::size_t(kFrames * 3 / 4)) << last_log_;
  for (std::size_t i = 0; i < query.size(); ++i) {
    // New ids continue after the map's: frame k of pass 2 is id kFrames + k; matches are map frames.
    const long k = query[i] - kFrames;
    ASSERT_GE(k, 0);
    ASSERT_LT(k, kFrames);
    EXPECT_LT(match[i], long{kFrames}) << "frame " << query[i] << " matched a frame of its own session";
    const Eigen::Matrix4d truth = lidar_pose(1, int(k));
    const Eigen::Matrix4d E = truth.inverse() * relocalised.poses[i];
    const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(E.topLeftCorner<3, 3>())).angle() * 180.0 / M_PI;
    EXPECT_LT((E.topRightCorner<3, 1>().norm()), 0.1) << "frame " << query[i];
    EXPECT_LT(angle, 0.5) << "frame " << query[i];
    // The map's frame, not the second session's own: y = 0.8 m, yaw 4 degrees.
    EXPECT_NEAR(relocalised.poses[i](1, 3), 0.8, 0.1);
  }
}

// The pose-graph path end to end: both passes as one drive, drifting odometry, the loops between
// the passes verified, the graph written as g2o and optimised. The g2o file holds every frame and
// the loops (match vertex -> query vertex, 120 s apart); the optimised trajectory (KITTI camera-0
// poses, as the input's) lies closer to the truth than the drifting odometry it started from.
TEST_F(LoopCli, DriftingOdometryIsCorrectedByTheVerifiedLoops) {
  ASSERT_EQ(run_dsc("simulate --poses " + q("drive/poses.txt") + " --times " + q("drive/times.txt") + " --calib " +
                    q("drive/calib.txt") + " --sim-seed 3 --out " + q("both")),
            0)
      << last_log_;
  ASSERT_EQ(run_dsc("loop --input " + q("both") + " --simulate-drift 4 --optimize --out " + q("loops.csv") +
                    " --g2o " + q("graph.g2o") + " --out-odometry " + q("odometry.txt") + " --out-trajectory " +
                    q("optimised.txt")),
            0)
      << last_log_;
  const dsc::PoseGraph g = dsc::read_g2o(root_ / "graph.g2o");
  ASSERT_EQ(g.poses.size(), std::size_t(2 * kFrames));
  std::size_t loops = 0;
  for (const auto& e : g.edges)
    if (e.loop) {
      ++loops;
      EXPECT_LT(e.from, std::size_t(kFrames)) << "a loop edge starts at its match, a frame of the first pass";
      EXPECT_GE(e.to, std::size_t(kFrames));
    }
  EXPECT_EQ(g.edges.size() - loops, std::size_t(2 * kFrames - 1));
  EXPECT_GE(loops, std::size_t(kFrames * 3 / 4)) << last_log_;
  const auto truth = dsc::io::read_poses(root_ / "both" / "poses.txt");
  const auto odometry = dsc::io::read_poses(root_ / "odometry.txt");
  const auto optimised = dsc::io::read_poses(root_ / "optimised.txt");
  ASSERT_EQ(optimised.size(), truth.size());
  const double before = dsc::ate_rmse(odometry, truth), after = dsc::ate_rmse(optimised, truth);
  EXPECT_GT(before, 0.01) << "the drift must be visible";
  EXPECT_LT(after, 0.5 * before) << before << " -> " << after << "\n" << last_log_;
}

}  // namespace
