// `dsc simulate` renders exactly the frames `dsc eval --sim` scores: with no simulator option
// given, the files it writes equal, byte for byte, the frames of eval::open_simulated with the
// library's defaults (the defaults `dsc eval` shares: seed 0, HDL-64E, the KITTI world profile
// of the sequence's name). The trajectory is the shipped demo drive under the name 07, so 07's
// world profile applies and no shared data is needed.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "dsc/eval/sources.hpp"
#include "dsc/io.hpp"
#include "dsc/sources.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<char> bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class SimulateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("dsc-simulate-cli-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "07");
    for (const char* f : {"poses.txt", "times.txt", "calib.txt"})
      fs::copy_file(fs::path(DSC_SOURCE_DIR) / "data" / "demo" / f, root_ / "07" / f);
  }
  void TearDown() override { fs::remove_all(root_); }

  // Runs `dsc simulate ARGS --frames 200:203 --out root/OUT`; returns its exit code.
  int simulate(const std::string& args, const std::string& out) const {
    const std::string cmd = std::string("'") + DSC_BINARY + "' simulate " + args + " --frames " + kFrames +
                            " --threads 2 --out '" + (root_ / out).string() + "' >/dev/null 2>&1";
    return std::system(cmd.c_str());
  }
  std::vector<char> written(const std::string& out, int k) const {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.bin", k);
    return bytes(root_ / out / "velodyne" / name);
  }
  // Frame `first + k` of eval's simulated source, through the same writer.
  std::vector<char> eval_frame(const dsc::eval::SimSourceOptions& so, int k) const {
    const auto opened = dsc::eval::open_simulated("07", so);
    const fs::path p = root_ / ("eval-" + std::to_string(k) + ".bin");
    dsc::io::write_kitti_bin(p, opened.source->frame(static_cast<std::size_t>(kFirst + k)));
    return bytes(p);
  }
  dsc::eval::SimSourceOptions eval_defaults() const {
    dsc::eval::SimSourceOptions so;  // what `dsc eval --sim 07 --sim-root ROOT` uses
    so.root = root_;
    return so;
  }

  static constexpr int kFirst = 200;
  static constexpr const char* kFrames = "200:203";
  fs::path root_;
};

TEST_F(SimulateCli, DefaultsRenderEvalsFramesByteForByte) {
  ASSERT_EQ(simulate("--sim 07 --sim-root '" + root_.string() + "'", "by-name"), 0);
  ASSERT_EQ(simulate("--sequence '" + (root_ / "07").string() + "'", "by-folder"), 0);
  const auto so = eval_defaults();
  for (int k = 0; k < 3; ++k) {
    const auto expected = eval_frame(so, k);
    ASSERT_GT(expected.size(), 50000u * 16u) << "frame " << kFirst + k;  // an HDL-64E scan
    EXPECT_EQ(written("by-name", k), expected) << "frame " << kFirst + k;
    EXPECT_EQ(written("by-folder", k), expected) << "frame " << kFirst + k;
  }
  EXPECT_FALSE(fs::exists(root_ / "by-name" / "velodyne" / "000003.bin"));
}

// poses.txt is the poses the scans were rendered at (x, y, yaw of the trajectory, the road's
// height, pitch and roll) as camera-0 poses Tr L Tr^-1, to 1e-12 (a product's last bit);
// poses_kitti.txt is the input trajectory, exactly. The demo drive's hill makes the two differ.
TEST_F(SimulateCli, PosesAreTheRenderedOnesAndTheTrajectorysBeside) {
  ASSERT_EQ(simulate("--sim 07 --sim-root '" + root_.string() + "'", "poses"), 0);
  const auto opened = dsc::eval::open_simulated("07", eval_defaults());
  const auto rendered = dsc::sources::rendered_lidar_poses(*opened.source, std::size_t(kFirst + 3));
  ASSERT_TRUE(rendered.has_value());
  const Eigen::Matrix4d Tr = dsc::io::read_calib_tr(root_ / "07" / "calib.txt"), Tr_inv = Tr.inverse();
  const auto input = dsc::io::read_poses(root_ / "07" / "poses.txt");
  const auto poses = dsc::io::read_poses(root_ / "poses" / "poses.txt");
  const auto kitti = dsc::io::read_poses(root_ / "poses" / "poses_kitti.txt");
  ASSERT_EQ(poses.size(), 3u);
  ASSERT_EQ(kitti.size(), 3u);
  double height_difference = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix4d L = (*rendered)[std::size_t(kFirst + k)];
    EXPECT_LE((poses[std::size_t(k)] - Tr * L * Tr_inv).cwiseAbs().maxCoeff(), 1e-12) << "frame " << kFirst + k;
    EXPECT_EQ(kitti[std::size_t(k)], input[std::size_t(kFirst + k)]) << "frame " << kFirst + k;
    const Eigen::Matrix4d K = Tr_inv * input[std::size_t(kFirst + k)] * Tr;  // the input's LiDAR pose
    EXPECT_NEAR(L(0, 3), K(0, 3), 1e-9);
    EXPECT_NEAR(L(1, 3), K(1, 3), 1e-9);
    height_difference = std::max(height_difference, std::abs(L(2, 3) - K(2, 3)));
  }
  EXPECT_GT(height_difference, 1e-3) << "the road's height is not the trajectory's: the test would not see a swap";
  // A reader of the folder sees the rendered poses.
  const auto back = dsc::eval::open_kitti(root_ / "poses");
  ASSERT_EQ(back.source->trajectory().size(), 3u);
  EXPECT_EQ(back.source->trajectory().camera_poses, poses);
}

TEST_F(SimulateCli, SeedProfileAndSensorOptionsAreEvalsOptions) {
  const std::string sim = "--sim 07 --sim-root '" + root_.string() + "'";
  ASSERT_EQ(simulate(sim + " --sim-seed 1", "seed1"), 0);
  ASSERT_EQ(simulate(sim + " --seed 1", "legacy-seed1"), 0);  // the older spelling
  ASSERT_EQ(simulate(sim + " --world-profile none", "none"), 0);
  ASSERT_EQ(simulate(sim + " --sensor vlp16", "vlp16"), 0);
  auto so = eval_defaults();
  const auto plain = eval_frame(so, 0);
  so.seed = 1;
  const auto seed1 = eval_frame(so, 0);
  EXPECT_NE(seed1, plain);
  EXPECT_EQ(written("seed1", 0), seed1);
  EXPECT_EQ(written("legacy-seed1", 0), seed1);
  so = eval_defaults();
  so.world_profile = "none";
  const auto none = eval_frame(so, 0);
  EXPECT_NE(none, plain);  // 07's profile changes the world these frames see
  EXPECT_EQ(written("none", 0), none);
  so = eval_defaults();
  so.sensor = "vlp16";
  EXPECT_EQ(written("vlp16", 0), eval_frame(so, 0));
}

TEST_F(SimulateCli, WorldKnobsApplyOnTopOfTheProfile) {
  ASSERT_EQ(simulate("--sim 07 --sim-root '" + root_.string() + "' --parked-occupancy 0", "empty-kerbs"), 0);
  auto so = eval_defaults();
  so.world_changes = {{"parked_occupancy", 0.0}};
  const auto expected = eval_frame(so, 0);
  EXPECT_NE(expected, eval_frame(eval_defaults(), 0));
  EXPECT_EQ(written("empty-kerbs", 0), expected);
}

TEST_F(SimulateCli, BadInputExitsTwoWithoutOutput) {
  EXPECT_EQ(WEXITSTATUS(simulate("--sim 99 --sim-root '" + root_.string() + "'", "missing")), 2);
  EXPECT_FALSE(fs::exists(root_ / "missing" / "velodyne" / "000000.bin"));
  EXPECT_EQ(WEXITSTATUS(simulate("--sim 07 --sim-root '" + root_.string() + "' --sensor nope", "bad-sensor")), 2);
}

// `dsc simulate --frames A:B` and every command's `--sim-frames A:B` read a range the same way
// (B exclusive): dsc loop streams the 3 frames simulate renders; an empty, reversed or
// non-numeric range is refused by both with exit 2.
TEST_F(SimulateCli, FrameRangesAreReadAlikeByEveryCommand) {
  const fs::path frames = root_ / "frames.csv";
  const std::string loop = std::string("'") + DSC_BINARY + "' loop --sim 07 --sim-root '" + root_.string() +
                           "' --no-verify --out '" + (root_ / "loops.csv").string() + "' --frames-out '" +
                           frames.string() + "' --sim-frames ";
  ASSERT_EQ(std::system((loop + kFrames + " >/dev/null 2>&1").c_str()), 0);
  std::ifstream in(frames);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 1 + 3);  // header + frames 200, 201, 202
  ASSERT_EQ(simulate("--sim 07 --sim-root '" + root_.string() + "'", "three"), 0);
  EXPECT_TRUE(fs::exists(root_ / "three" / "velodyne" / "000002.bin"));
  EXPECT_FALSE(fs::exists(root_ / "three" / "velodyne" / "000003.bin"));
  for (const char* bad : {"203:203", "203:200", "x:203", "-1:203", "200:2x3"}) {
    EXPECT_EQ(WEXITSTATUS(std::system((loop + bad + " >/dev/null 2>&1").c_str())), 2) << bad;
    const std::string sim = std::string("'") + DSC_BINARY + "' simulate --sim 07 --sim-root '" + root_.string() +
                            "' --frames " + bad + " --out '" + (root_ / "bad").string() + "' >/dev/null 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(sim.c_str())), 2) << bad;
    EXPECT_FALSE(fs::exists(root_ / "bad" / "velodyne" / "000000.bin")) << bad;
  }
}

}  // namespace
