// KITTI scans, ground truth text files and the KITTI-layout sequence.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/io.hpp"
#include "io_test_util.hpp"
#include "test_data.hpp"

namespace fs = std::filesystem;
using dsc::test::expect_file_error;
using dsc::test::shared_data;
using dsc::test::temp_dir;
using dsc::test::write_bytes;

namespace {

fs::path kitti(const std::string& seq) { return shared_data() / "kitti" / "sequences" / seq; }

Eigen::Matrix4d some_pose(int k) {
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  P.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.1 * k + 0.3, Eigen::Vector3d(0.2, 1.0, -0.1).normalized()).toRotationMatrix();
  P.block<3, 1>(0, 3) = Eigen::Vector3d(1.0 / 3.0 * k, -2.5e-7 * k, 123.456789012345 + k);
  return P;
}

// A KITTI folder with `n` poses/times and scans for the given frame indices.
fs::path make_sequence(const std::string& name, std::size_t n, const std::vector<std::size_t>& scans) {
  const fs::path dir = temp_dir(name) / "07";
  fs::create_directories(dir / "velodyne");
  std::vector<Eigen::Matrix4d> poses;
  std::vector<double> times;
  for (std::size_t k = 0; k < n; ++k) {
    poses.push_back(some_pose(static_cast<int>(k)));
    times.push_back(0.1 * static_cast<double>(k));
  }
  dsc::io::write_poses(dir / "poses.txt", poses);
  dsc::io::write_times(dir / "times.txt", times);
  for (std::size_t idx : scans) {
    dsc::PointCloud c;
    for (std::size_t j = 0; j <= idx % 5; ++j) c.points.push_back({float(idx), float(j), 0.f, 1.f});
    char file[32];
    std::snprintf(file, sizeof file, "%06zu.bin", idx);
    dsc::io::write_kitti_bin(dir / "velodyne" / file, c);
  }
  return dir;
}

}  // namespace

// ---- real data ---------------------------------------------------------------------------------

TEST(KittiReal, Frame0Has124668Points) {
  DSC_REQUIRE_SHARED_DATA();
  const auto cloud = dsc::io::read_kitti_bin(kitti("00") / "velodyne" / "000000.bin");
  EXPECT_EQ(cloud.size(), 124668u);
  for (const auto& p : cloud.points) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    ASSERT_LT(std::abs(p.x), 130.f);
    ASSERT_LT(std::abs(p.z), 30.f);
  }
}

TEST(KittiReal, PosesTimesCalibOf00) {
  DSC_REQUIRE_SHARED_DATA();
  const auto poses = dsc::io::read_poses(kitti("00") / "poses.txt");
  ASSERT_EQ(poses.size(), 4541u);
  EXPECT_DOUBLE_EQ(poses[1](0, 0), 0.9999978);
  EXPECT_DOUBLE_EQ(poses[1](2, 3), 0.8586941);
  EXPECT_EQ(poses[1].row(3), Eigen::RowVector4d(0, 0, 0, 1));
  const auto times = dsc::io::read_times(kitti("00") / "times.txt");
  ASSERT_EQ(times.size(), 4541u);
  EXPECT_DOUBLE_EQ(times[1], 0.1037359);
  EXPECT_NEAR(times.back(), 470.58, 0.01);
  const auto Tr = dsc::io::read_calib_tr(kitti("00") / "calib.txt");
  EXPECT_DOUBLE_EQ(Tr(0, 0), 4.276802385584e-04);
  EXPECT_DOUBLE_EQ(Tr(2, 3), -2.921968648686e-01);
  EXPECT_EQ(Tr.row(3), Eigen::RowVector4d(0, 0, 0, 1));
}

TEST(KittiReal, TrajectoryLidarPoseOfFrame0IsIdentity) {
  DSC_REQUIRE_SHARED_DATA();
  const auto t = dsc::io::read_trajectory(kitti("00"));
  ASSERT_EQ(t.size(), 4541u);
  EXPECT_TRUE(t.has_times());
  EXPECT_FALSE(t.Tr.isIdentity(1e-3));
  EXPECT_TRUE(t.lidar_pose(0).isIdentity(1e-6)) << t.lidar_pose(0);
}

TEST(KittiReal, TrajectoryOf03WithoutCalibUsesIdentityTr) {
  DSC_REQUIRE_SHARED_DATA();
  ASSERT_FALSE(fs::exists(kitti("03") / "calib.txt"));
  const auto t = dsc::io::read_trajectory(kitti("03"));
  EXPECT_EQ(t.size(), 801u);
  EXPECT_EQ(t.times.size(), 801u);
  EXPECT_TRUE(t.Tr.isIdentity(0.0));
  EXPECT_EQ(t.lidar_pose(5), t.camera_poses[5]);
}

TEST(KittiReal, SparseSequence00ExposesThe11Frames) {
  DSC_REQUIRE_SHARED_DATA();
  const dsc::io::KittiSequence seq(kitti("00") / "velodyne", {/*allow_sparse=*/true});
  EXPECT_EQ(seq.name(), "00");
  EXPECT_TRUE(seq.sparse());
  const std::vector<std::size_t> expected{0, 1, 2, 3, 4, 5, 15, 94, 95, 198, 199};
  ASSERT_EQ(seq.size(), expected.size());
  const auto full = dsc::io::read_trajectory(kitti("00"));
  for (std::size_t i = 0; i < seq.size(); ++i) {
    EXPECT_EQ(seq.frame_index(i), expected[i]);
    EXPECT_EQ(seq.trajectory().camera_poses[i], full.camera_poses[expected[i]]);
    EXPECT_EQ(seq.time(i), full.times[expected[i]]);
    EXPECT_EQ(seq.lidar_pose(i), full.lidar_pose(expected[i]));
  }
  EXPECT_EQ(seq.frame(0).size(), 124668u);
}

TEST(KittiReal, Sequence00ByDefaultRefusesTheMissingScans) {
  DSC_REQUIRE_SHARED_DATA();
  try {
    dsc::io::KittiSequence seq(kitti("00"));
    FAIL() << "no error";
  } catch (const dsc::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("11 scans"), std::string::npos) << msg;
    EXPECT_NE(msg.find("4541 poses"), std::string::npos) << msg;
    EXPECT_NE(msg.find("velodyne"), std::string::npos) << msg;
  }
}

// ---- round trips -------------------------------------------------------------------------------

TEST(KittiBin, WriteThenReadGivesIdenticalBytes) {
  const auto dir = temp_dir("io_bin_rt");
  dsc::PointCloud c;
  for (int i = 0; i < 1000; ++i) {
    const float f = static_cast<float>(i);
    c.points.push_back({std::sin(0.37f * f) * 50.f, std::cos(0.11f * f) * 30.f, 0.001f * f - 1.7f, float(i % 7) / 7.f});
  }
  dsc::io::write_kitti_bin(dir / "a.bin", c);
  const auto bytes = dsc::read_file(dir / "a.bin");
  ASSERT_EQ(bytes.size(), 16000u);
  EXPECT_EQ(std::memcmp(bytes.data(), c.points.data(), bytes.size()), 0);
  const auto back = dsc::io::read_kitti_bin(dir / "a.bin");
  ASSERT_EQ(back.size(), c.size());
  EXPECT_EQ(std::memcmp(back.points.data(), c.points.data(), bytes.size()), 0);
  dsc::io::write_kitti_bin(dir / "b.bin", back);
  EXPECT_EQ(dsc::read_file(dir / "b.bin"), bytes);
}

TEST(KittiBin, EmptyFileIsAnEmptyScan) {
  const auto dir = temp_dir("io_bin_empty");
  dsc::io::write_kitti_bin(dir / "e.bin", {});
  EXPECT_EQ(fs::file_size(dir / "e.bin"), 0u);
  EXPECT_TRUE(dsc::io::read_kitti_bin(dir / "e.bin").empty());
}

TEST(KittiBin, NonFinitePointsAreDropped) {
  const auto dir = temp_dir("io_bin_nan");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float raw[6][4] = {{1, 2, 3, 4}, {nan, 0, 0, 1}, {5, 6, 7, 8}, {0, 0, -inf, 1}, {0, nan, 0, 1}, {9, 10, 11, nan}};
  write_bytes(dir / "n.bin", raw, sizeof raw);
  const auto c = dsc::io::read_kitti_bin(dir / "n.bin");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.points[0].x, 1.f);
  EXPECT_EQ(c.points[1].y, 6.f);
  EXPECT_EQ(c.points[2].z, 11.f);  // a NaN intensity does not drop the point
}

TEST(KittiText, PosesAndTimesRoundTripExactly) {
  const auto dir = temp_dir("io_poses_rt");
  std::vector<Eigen::Matrix4d> poses;
  std::vector<double> times;
  for (int k = 0; k < 50; ++k) {
    poses.push_back(some_pose(k));
    times.push_back(k * 0.1037359 + 1e-13 * k);
  }
  poses.push_back(Eigen::Matrix4d::Identity());
  times.push_back(0.0);
  dsc::io::write_poses(dir / "poses.txt", poses);
  dsc::io::write_times(dir / "times.txt", times);
  const auto p2 = dsc::io::read_poses(dir / "poses.txt");
  const auto t2 = dsc::io::read_times(dir / "times.txt");
  ASSERT_EQ(p2.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_EQ(p2[k].topRows<3>(), poses[k].topRows<3>()) << k;  // bit-exact
    EXPECT_EQ(p2[k].row(3), Eigen::RowVector4d(0, 0, 0, 1));
  }
  EXPECT_EQ(t2, times);
  const auto t = dsc::io::read_trajectory(dir);
  EXPECT_EQ(t.size(), poses.size());
  Eigen::Matrix4d Tr = some_pose(3);
  Tr.row(3) << 0, 0, 0, 1;
  dsc::io::write_calib_tr(dir / "calib.txt", Tr);
  EXPECT_EQ(dsc::io::read_calib_tr(dir / "calib.txt"), Tr);
  EXPECT_EQ(dsc::io::read_trajectory(dir).Tr, Tr);
}

TEST(KittiText, TextDetailsAccepted) {
  const auto dir = temp_dir("io_text_ok");
  // CRLF, tabs, leading '+', trailing blank lines; calib with other lines first.
  dsc::write_file_atomic(dir / "times.txt", "0\r\n+1.5e-1\t\r\n  2\n\n\n");
  EXPECT_EQ(dsc::io::read_times(dir / "times.txt"), (std::vector<double>{0.0, 0.15, 2.0}));
  dsc::write_file_atomic(dir / "calib.txt", "P0: 1 2 3 4 5 6 7 8 9 10 11 12\nTr: 1 0 0 1 0 1 0 2 0 0 1 3\n");
  const auto Tr = dsc::io::read_calib_tr(dir / "calib.txt");
  EXPECT_EQ(Tr.col(3), Eigen::Vector4d(1, 2, 3, 1));
  EXPECT_TRUE((Tr.topLeftCorner<3, 3>().isIdentity(0.0)));
  dsc::write_file_atomic(dir / "empty.txt", "");
  EXPECT_TRUE(dsc::io::read_poses(dir / "empty.txt").empty());
}

// ---- bad input ---------------------------------------------------------------------------------

TEST(KittiErrors, BinSizeNotAMultipleOf16) {
  const auto dir = temp_dir("io_bad_bin");
  const std::string bytes(1000003, '\0');
  dsc::write_file_atomic(dir / "t.bin", bytes);
  expect_file_error([&] { dsc::io::read_kitti_bin(dir / "t.bin"); }, dir / "t.bin",
                    "size 1000003 is not a multiple of 16-byte records");
}

TEST(KittiErrors, MissingFileAndFolder) {
  const auto dir = temp_dir("io_missing");
  expect_file_error([&] { dsc::io::read_kitti_bin(dir / "nope.bin"); }, dir / "nope.bin", "no such file");
  expect_file_error([&] { dsc::io::read_poses(dir / "poses.txt"); }, dir / "poses.txt", "no such file");
  expect_file_error([&] { dsc::io::read_kitti_bin(dir); }, dir, "is a directory");
  expect_file_error([&] { dsc::io::read_trajectory(dir); }, dir / "poses.txt", "no such file");
  expect_file_error([&] { dsc::io::KittiSequence s(dir / "absent"); }, dir / "absent", "no such folder");
  expect_file_error([&] { dsc::io::KittiSequence s(dir); }, dir, "no frame files");
}

TEST(KittiErrors, MalformedPoseLineNamesTheLine) {
  const auto dir = temp_dir("io_bad_pose");
  const std::string good = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  dsc::write_file_atomic(dir / "a.txt", good + good + "1 0 0 0 0 1 0 0 0 0 1\n");
  expect_file_error([&] { dsc::io::read_poses(dir / "a.txt"); }, dir / "a.txt", "line 3: expected 12 numbers");
  dsc::write_file_atomic(dir / "b.txt", good + "1 0 0 0 0 1 0 0 0 0 1 0 7\n");
  expect_file_error([&] { dsc::io::read_poses(dir / "b.txt"); }, dir / "b.txt", "found 13");
  dsc::write_file_atomic(dir / "c.txt", good + good + good + good + "1 0 0 0 0 x1 0 0 0 0 1 0\n");
  expect_file_error([&] { dsc::io::read_poses(dir / "c.txt"); }, dir / "c.txt", "line 5: 'x1' is not a number");
  dsc::write_file_atomic(dir / "d.txt", good + "1 0 0 0 0 1 0 0 0 0 1 0.5.5\n");
  expect_file_error([&] { dsc::io::read_poses(dir / "d.txt"); }, dir / "d.txt", "line 2: '0.5.5' is not a number");
  dsc::write_file_atomic(dir / "e.txt", good + "\n" + good);
  expect_file_error([&] { dsc::io::read_poses(dir / "e.txt"); }, dir / "e.txt", "line 2: empty line");
  dsc::write_file_atomic(dir / "f.txt", good + "1 0 0 nan 0 1 0 0 0 0 1 0\n");
  expect_file_error([&] { dsc::io::read_poses(dir / "f.txt"); }, dir / "f.txt", "line 2: non-finite");
  dsc::write_file_atomic(dir / "g.txt", "0.1\n0.2 0.3\n");
  expect_file_error([&] { dsc::io::read_times(dir / "g.txt"); }, dir / "g.txt", "line 2: expected 1 number");
  dsc::write_file_atomic(dir / "calib.txt", "P0: 1 2 3\n");
  expect_file_error([&] { dsc::io::read_calib_tr(dir / "calib.txt"); }, dir / "calib.txt", "no 'Tr:' line");
  dsc::write_file_atomic(dir / "calib2.txt", "Tr: 1 2 3\n");
  expect_file_error([&] { dsc::io::read_calib_tr(dir / "calib2.txt"); }, dir / "calib2.txt", "line 1: expected 12");
}

TEST(KittiErrors, TimesPosesCountMismatch) {
  const auto dir = make_sequence("io_mismatch_t", 5, {0, 1, 2, 3, 4});
  dsc::io::write_times(dir / "times.txt", {0.0, 0.1, 0.2});
  expect_file_error([&] { dsc::io::read_trajectory(dir); }, dir / "times.txt", "3 times but");
  expect_file_error([&] { dsc::io::read_trajectory(dir); }, dir / "poses.txt", "has 5 poses");
}

TEST(KittiSequence, CompleteFolderByDirOrVelodyne) {
  const auto dir = make_sequence("io_seq_ok", 4, {0, 1, 2, 3});
  for (const auto& arg : {dir, dir / "velodyne", fs::path(dir.string() + "/")}) {
    const dsc::io::KittiSequence seq(arg);
    EXPECT_EQ(seq.name(), "07");
    EXPECT_EQ(seq.dir(), dir);
    ASSERT_EQ(seq.size(), 4u);
    EXPECT_FALSE(seq.sparse());
    EXPECT_EQ(seq.trajectory().size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(seq.frame_index(i), i);
      EXPECT_EQ(seq.frame(i).size(), i % 5 + 1);
      EXPECT_EQ(seq.frame(i).points[0].x, float(i));
    }
    EXPECT_EQ(seq.frame_path(2).filename(), "000002.bin");
  }
}

TEST(KittiSequence, ScansPosesMismatchNamesBothCounts) {
  const auto dir = make_sequence("io_seq_count", 5, {0, 1, 2});
  expect_file_error([&] { dsc::io::KittiSequence s(dir); }, dir / "velodyne", "3 scans but");
  expect_file_error([&] { dsc::io::KittiSequence s(dir); }, dir / "poses.txt", "has 5 poses");
}

TEST(KittiSequence, GapIsAnErrorUnlessSparse) {
  const auto dir = make_sequence("io_seq_gap", 6, {0, 2, 5});
  fs::remove(dir / "poses.txt");  // raw scans, no ground truth: only contiguity is checked
  fs::remove(dir / "times.txt");
  expect_file_error([&] { dsc::io::KittiSequence s(dir); }, dir / "velodyne", "000001.bin is missing");
  const dsc::io::KittiSequence sparse(dir, {true});
  ASSERT_EQ(sparse.size(), 3u);
  EXPECT_EQ(sparse.frame_index(2), 5u);
  EXPECT_EQ(sparse.trajectory().size(), 0u);
  EXPECT_EQ(sparse.frame(2).size(), 1u);
}

TEST(KittiSequence, SparseSubsetOfPoses) {
  const auto dir = make_sequence("io_seq_sparse", 10, {1, 4, 9});
  dsc::write_file_atomic(dir / "velodyne" / "notes.txt", "ignored");
  dsc::write_file_atomic(dir / "velodyne" / "abc.bin", "ignored");
  const dsc::io::KittiSequence seq(dir, {true});
  ASSERT_EQ(seq.size(), 3u);
  const auto full = dsc::io::read_trajectory(dir);
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t k = seq.frame_index(i);
    EXPECT_EQ(seq.trajectory().camera_poses[i], full.camera_poses[k]);
    EXPECT_EQ(seq.time(i), full.times[k]);
    EXPECT_EQ(seq.frame(i).points[0].x, float(k));
  }
  // A scan beyond the poses is an error even when sparse.
  dsc::io::write_kitti_bin(dir / "velodyne" / "000010.bin", {});
  expect_file_error([&] { dsc::io::KittiSequence s(dir, {true}); }, dir / "velodyne" / "000010.bin", "has no pose");
}
