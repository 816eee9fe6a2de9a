// Every reader of dsc_sources on recordings that hold the same frames as one KITTI-layout folder
// (tests/sources/make_fixtures.py: real KITTI 00 scans, or simulated ones without the shared
// data): same points, same times, same descriptors; ground truth from TUM / KITTI files; bad input.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../io/io_test_util.hpp"
#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/sources.hpp"
#include "dsc/sources/livox.hpp"

namespace {

namespace fs = std::filesystem;
using dsc::sources::InputOptions;
using dsc::sources::open_input;
using dsc::sources::OpenedSource;

const fs::path kFx = DSC_SOURCES_FIXTURES;

#define NEED_FIXTURES()                                                                  \
  if (!fs::exists(kFx / "kitti" / "poses.txt")) GTEST_SKIP() << "no fixtures in " << kFx

const OpenedSource& reference() {
  static const OpenedSource ref = open_input(kFx / "kitti");
  return ref;
}

void expect_same_frames(const OpenedSource& got, const std::string& what, const OpenedSource& reference_source = reference()) {
  const auto& ref = *reference_source.source;
  ASSERT_EQ(got.source->size(), ref.size()) << what;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const dsc::PointCloud a = ref.frame(i), b = got.source->frame(i);
    ASSERT_EQ(a.size(), b.size()) << what << " frame " << i;
    std::size_t differ = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      const auto &p = a.points[k], &q = b.points[k];
      differ += p.x != q.x || p.y != q.y || p.z != q.z || p.intensity != q.intensity;
    }
    EXPECT_EQ(differ, 0u) << what << " frame " << i;
  }
}

// Frame times equal the KITTI folder's (up to the nanoseconds bags store them in).
void expect_same_times(const OpenedSource& got, const std::string& what, double offset = 0, double tol = 1e-9) {
  const auto& ref = reference().source->trajectory().times;
  const auto& t = got.source->trajectory().times;
  ASSERT_EQ(t.size(), ref.size()) << what;
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i] - offset, ref[i], tol) << what << " frame " << i;
}

struct Case {
  const char* path;
  const char* kind;
};

const Case kCases[] = {
    {"pcd", "folder"},          {"ply_bin", "folder"},    {"ply_ascii", "folder"}, {"names_ns", "folder"},
    {"bag_none.bag", "rosbag"}, {"bag_bz2.bag", "rosbag"}, {"bag_lz4.bag", "rosbag"}, {"bag_odd.bag", "rosbag"},
    {"ros2.db3", "ros2"},       {"ros2_dir", "ros2"},     {"none.mcap", "mcap"},   {"lz4.mcap", "mcap"},
    {"zstd.mcap", "mcap"},      {"ros2_zstd_file", "ros2"}, {"ros2_zstd_message", "ros2"},
    {"mcap_zstd_file", "mcap"}, {"mcap_zstd_message", "mcap"},
};

TEST(Sources, EveryReaderYieldsTheKittiFolderFramesAndTimes) {
  NEED_FIXTURES();
  EXPECT_EQ(reference().info.kind, "kitti");
  for (const auto& c : kCases) {
    SCOPED_TRACE(c.path);
    EXPECT_EQ(dsc::sources::detect_format(kFx / c.path), c.kind);
    const OpenedSource s = open_input(kFx / c.path);
    EXPECT_EQ(s.info.kind, c.kind);
    expect_same_frames(s, c.path);
    if (std::string(c.path) == "names_ns") {
      expect_same_times(s, c.path, 1.5e9, 1e-6);  // 1.5e9 s + t, as nanoseconds in the name
    } else {
      expect_same_times(s, c.path);
    }
    EXPECT_TRUE(s.source->trajectory().camera_poses.empty()) << "no ground truth in " << c.path;
    EXPECT_FALSE(s.info.fields.empty());
  }
}

TEST(Sources, EveryReaderGivesTheSameDescriptors) {
  NEED_FIXTURES();
  const dsc::MethodPtr sc = dsc::make_method("sc");
  const auto& ref = *reference().source;
  std::vector<dsc::Descriptor> want;
  for (std::size_t i = 0; i < ref.size(); ++i) want.push_back(sc->describe(ref.frame(i)));
  for (const char* p : {"ply_ascii", "bag_odd.bag", "ros2_dir", "zstd.mcap", "ros2_zstd_file", "ros2_zstd_message",
                        "mcap_zstd_file", "mcap_zstd_message"}) {
    const OpenedSource s = open_input(kFx / p);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const dsc::Descriptor d = sc->describe(s.source->frame(i));
      EXPECT_EQ(d.values, want[i].values) << p << " frame " << i;
      EXPECT_EQ(d.key, want[i].key) << p << " frame " << i;
    }
  }
}

TEST(Sources, BagTopicsAreListedAndChosen) {
  NEED_FIXTURES();
  const OpenedSource bag = open_input(kFx / "bag_lz4.bag");
  EXPECT_EQ(bag.info.topic, "/velodyne_points");
  ASSERT_EQ(bag.info.topics.size(), 2u);
  EXPECT_EQ(bag.info.topics[0].name, "/imu");
  EXPECT_EQ(bag.info.topics[0].type, "sensor_msgs/Imu");
  EXPECT_EQ(bag.info.topics[0].messages, reference().source->size());
  EXPECT_EQ(bag.info.topics[1].type, "sensor_msgs/PointCloud2");
  const fs::path two = kFx / "bag_two.bag";
  dsc::test::expect_file_error([&] { open_input(two); }, two, "several LiDAR topics; pick one with --topic (topics: /a");
  InputOptions o;
  o.topic = "/b";
  EXPECT_EQ(open_input(two, o).source->size(), 2u);
  o.topic = "/nope";
  dsc::test::expect_file_error([&] { open_input(two, o); }, two, "no topic /nope (topics: /a");
  o.topic = "/imu";
  dsc::test::expect_file_error([&] { open_input(two, o); }, two, "topic /imu is sensor_msgs/Imu, not sensor_msgs/PointCloud2 or a Livox CustomMsg");
  const OpenedSource db = open_input(kFx / "ros2.db3");
  EXPECT_EQ(db.info.topic, "/points");
  EXPECT_EQ(db.info.topics.size(), 2u);
  const OpenedSource mc = open_input(kFx / "lz4.mcap");
  EXPECT_EQ(mc.info.topic, "/points");
  EXPECT_EQ(mc.info.topics.size(), 2u);
}

// Livox CustomMsg in every container (ROS 1 livox_ros_driver and livox_ros_driver2 bags by genpy,
// a ROS 2 .db3 and a zstd MCAP in CDR): a LiDAR topic like PointCloud2, the points of the KITTI
// folder with the Livox intensity (the reflectivity), the same times and descriptors.
TEST(Sources, LivoxCustomMsgInEveryContainer) {
  NEED_FIXTURES();
  const OpenedSource ref = open_input(kFx / "livox_kitti");
  const dsc::MethodPtr sc = dsc::make_method("sc");
  for (const Case& c : {Case{"livox.bag", "rosbag"}, Case{"livox2.bag", "rosbag"}, Case{"livox.db3", "ros2"},
                        Case{"livox.mcap", "mcap"}}) {
    SCOPED_TRACE(c.path);
    const OpenedSource s = open_input(kFx / c.path);
    EXPECT_EQ(s.info.kind, c.kind);
    EXPECT_EQ(s.info.topic, c.kind == std::string("rosbag") ? "/livox/lidar" : "/points");
    ASSERT_EQ(s.info.topics.size(), 2u);  // the IMU topic is listed, not read
    EXPECT_EQ(s.info.fields, dsc::sources::livox_fields());
    expect_same_frames(s, c.path, ref);
    expect_same_times(s, c.path);
    for (std::size_t i = 0; i < ref.source->size(); ++i) {
      const dsc::Descriptor want = sc->describe(ref.source->frame(i)), got = sc->describe(s.source->frame(i));
      EXPECT_EQ(got.values, want.values) << c.path << " frame " << i;
    }
  }
  // The reflectivity is the intensity: not all zero, at most 255.
  const dsc::PointCloud f = open_input(kFx / "livox.bag").source->frame(0);
  float top = 0.f;
  for (const auto& p : f.points) top = std::max(top, p.intensity);
  EXPECT_GT(top, 0.f);
  EXPECT_LE(top, 255.f);
  // A Livox topic asked for by name; the IMU topic is no LiDAR topic.
  InputOptions o;
  o.topic = "/livox/lidar";
  EXPECT_EQ(open_input(kFx / "livox2.bag", o).source->size(), ref.source->size());
  o.topic = "/livox/imu";
  dsc::test::expect_file_error([&] { open_input(kFx / "livox2.bag", o); }, kFx / "livox2.bag",
                               "topic /livox/imu is sensor_msgs/Imu, not sensor_msgs/PointCloud2 or a Livox CustomMsg");
}

TEST(Sources, PosesFromTumAndKittiFilesMatchTheKittiGroundTruth) {
  NEED_FIXTURES();
  const auto& ref = *reference().source;
  InputOptions o;
  o.poses = kFx / "tum.txt";
  o.poses_format = "tum";
  for (const char* p : {"pcd", "bag_bz2.bag", "ros2.db3", "none.mcap"}) {
    const OpenedSource s = open_input(kFx / p, o);
    ASSERT_EQ(s.source->trajectory().size(), s.source->size()) << p;
    // TUM holds LiDAR poses: lidar_pose(i) is the TUM pose, the KITTI folder's Tr^-1 P Tr; the
    // position exactly, the rotation to the orthonormality of KITTI's 7-digit matrices (2e-7).
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const Eigen::Matrix4d d = s.source->lidar_pose(i) - ref.lidar_pose(i);
      const double dt = d.topRightCorner<3, 1>().cwiseAbs().maxCoeff();
      const double dr = d.topLeftCorner<3, 3>().cwiseAbs().maxCoeff();
      EXPECT_LT(dt, 1e-9) << p << " frame " << i;
      EXPECT_LT(dr, 1e-6) << p << " frame " << i;
    }
    // Its ground plane is the LiDAR's x-y plane: ground_xz(i) = (-y, x) of the LiDAR position.
    const Eigen::Vector2d g = s.source->trajectory().ground_xz(1);
    EXPECT_NEAR(g.x(), -ref.lidar_pose(1)(1, 3), 1e-9);
    EXPECT_NEAR(g.y(), ref.lidar_pose(1)(0, 3), 1e-9);
  }
  // KITTI camera poses with the calib.txt beside them: the very poses of the folder.
  o.poses = kFx / "kitti" / "poses.txt";
  o.poses_format = "kitti";
  const OpenedSource k = open_input(kFx / "ply_bin", o);
  for (std::size_t i = 0; i < k.source->size(); ++i)
    EXPECT_EQ(k.source->trajectory().camera_poses[i], reference().source->trajectory().camera_poses[i]);
  EXPECT_EQ(k.source->trajectory().Tr, reference().source->trajectory().Tr);
}

TEST(Sources, TumPosesOutsideTheToleranceAreAnError) {
  NEED_FIXTURES();
  const fs::path tmp = fs::path(testing::TempDir()) / "shifted_tum.txt";
  {
    std::ifstream in(kFx / "tum.txt");
    std::ofstream out(tmp);
    std::string line;
    while (std::getline(in, line)) {
      if (line[0] == '#') continue;
      const double t = std::stod(line.substr(0, line.find(' ')));
      out << (t + 0.5) << line.substr(line.find(' ')) << "\n";
    }
  }
  InputOptions o;
  o.poses = tmp;
  o.poses_format = "tum";
  dsc::test::expect_file_error([&] { open_input(kFx / "pcd", o); }, tmp, "have no pose within 0.05 s");
  o.poses_tolerance_s = 0.6;
  EXPECT_EQ(open_input(kFx / "pcd", o).source->trajectory().size(), reference().source->size());
  o.poses = kFx / "tum.txt";
  dsc::test::expect_file_error([&] { open_input(kFx / "ply_bin" / "frame_0.ply", o); }, o.poses,
                               "the input has no timestamps");
}

// A copy of `file` cut to `bytes` bytes.
fs::path cut(const fs::path& file, std::uintmax_t bytes, const std::string& name) {
  const fs::path out = fs::path(testing::TempDir()) / name;
  std::ifstream in(file, std::ios::binary);
  std::string data(static_cast<std::size_t>(bytes), '\0');
  in.read(data.data(), static_cast<std::streamsize>(bytes));
  std::ofstream(out, std::ios::binary).write(data.data(), static_cast<std::streamsize>(bytes));
  return out;
}

TEST(Sources, BadRecordingsAreClearErrorsNamingTheFile) {
  NEED_FIXTURES();
  const fs::path bag = kFx / "bag_lz4.bag";
  const auto size = fs::file_size(bag);
  const fs::path half = cut(bag, size / 2, "half.bag");
  dsc::test::expect_file_error([&] { open_input(half); }, half, "truncated bag: its index at offset");
  const fs::path tail = cut(bag, size - 10, "tail.bag");
  dsc::test::expect_file_error([&] { open_input(tail); }, tail, "truncated");
  const fs::path head = cut(bag, 20, "head.bag");
  dsc::test::expect_file_error([&] { open_input(head); }, head, "truncated");

  const fs::path noz = kFx / "bag_noz.bag";
  const OpenedSource s = open_input(noz);
  dsc::test::expect_file_error([&] { s.source->frame(0); }, noz, "PointCloud2 has no z field (fields: x y intensity)");
  const fs::path noz2 = kFx / "ros2_noz.db3";
  const OpenedSource s2 = open_input(noz2);
  dsc::test::expect_file_error([&] { s2.source->frame(0); }, noz2, "PointCloud2 has no z field");

  const fs::path db = kFx / "ros2.db3";
  const fs::path db_half = cut(db, fs::file_size(db) / 2, "half.db3");
  dsc::test::expect_file_error([&] { open_input(db_half); }, db_half, "is this a complete ROS 2 .db3 bag?");
  const fs::path not_db = cut(kFx / "tum.txt", 200, "text.db3");
  dsc::test::expect_file_error([&] { open_input(not_db); }, not_db, "is this a complete ROS 2 .db3 bag?");

  for (const char* m : {"none.mcap", "zstd.mcap"}) {
    const fs::path f = kFx / m;
    const fs::path c = cut(f, fs::file_size(f) * 2 / 3, std::string("cut_") + m);
    dsc::test::expect_file_error([&] { open_input(c); }, c, "truncated MCAP");
  }

  // A PLY whose header promises twice its vertices.
  const fs::path ply = kFx / "ply_bin" / "frame_0.ply";
  std::ifstream in(ply, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = bytes.find("element vertex ") + 15;
  const auto end = bytes.find('\n', at);
  const std::size_t n = std::stoul(bytes.substr(at, end - at));
  bytes.replace(at, end - at, std::to_string(2 * n));
  const fs::path dir = fs::path(testing::TempDir()) / "lying_ply";
  fs::create_directories(dir);
  std::ofstream(dir / "0.ply", std::ios::binary) << bytes;
  const OpenedSource lying = open_input(dir);
  dsc::test::expect_file_error([&] { lying.source->frame(0); }, dir / "0.ply", "truncated PLY: element vertex");
}

TEST(Sources, DetectionAndFormatErrors) {
  NEED_FIXTURES();
  const fs::path nothing = kFx / "no_such.bag";
  dsc::test::expect_file_error([&] { open_input(nothing); }, nothing, "no such file or folder");
  dsc::test::expect_file_error([&] { dsc::sources::detect_format(kFx / "tum.txt"); }, kFx / "tum.txt",
                               "unknown kind of input");
  InputOptions o;
  o.format = "rosbag";
  dsc::test::expect_file_error([&] { open_input(kFx / "none.mcap", o); }, kFx / "none.mcap", "not a ROS 1 bag");
  o.format = "mcap";
  dsc::test::expect_file_error([&] { open_input(kFx / "bag_none.bag", o); }, kFx / "bag_none.bag", "not an MCAP file");
  EXPECT_EQ(dsc::sources::detect_format(kFx / "kitti"), "kitti");
  EXPECT_EQ(dsc::sources::detect_format(kFx / "kitti" / "velodyne"), "kitti");
}

}  // namespace

namespace {

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

TEST(Sources, MulranFolderWithItsGroundTruth) {
  const fs::path d = fs::path(testing::TempDir()) / "mulran_seq";
  fs::remove_all(d);
  fs::create_directories(d / "Ouster");
  dsc::PointCloud c;
  for (int k = 0; k < 50; ++k) c.points.push_back({static_cast<float>(k), 1.f, 2.f, 3.f});
  const char* names[] = {"1566535000100000000", "1566535000200000000", "1566535000300000000"};
  for (const char* n : names) dsc::io::write_kitti_bin(d / "Ouster" / (std::string(n) + ".bin"), c);
  // Poses 10 m apart along x, stamped 1 ms after each scan.
  write_text(d / "global_pose.csv",
             "1566535000101000000,1,0,0,100,0,1,0,200,0,0,1,5\n1566535000201000000,1,0,0,110,0,1,0,200,0,0,1,5\n"
             "1566535000301000000,1,0,0,120,0,1,0,200,0,0,1,5\n");
  EXPECT_EQ(dsc::sources::detect_format(d), "mulran");
  const OpenedSource s = open_input(d);
  ASSERT_EQ(s.source->size(), 3u);
  EXPECT_EQ(s.source->frame(1).size(), 50u);
  EXPECT_NEAR(s.source->time(2) - s.source->time(0), 0.2, 1e-6);
  ASSERT_EQ(s.source->trajectory().size(), 3u);
  EXPECT_NEAR((s.source->trajectory().ground_xz(2) - s.source->trajectory().ground_xz(0)).norm(), 20.0, 1e-9);
  EXPECT_NEAR(s.source->lidar_pose(1)(0, 3), 110.0, 1e-9);
  // A ground truth in another time base is refused.
  write_text(d / "global_pose.csv", "1566535,1,0,0,100,0,1,0,200,0,0,1,5\n");
  dsc::test::expect_file_error([&] { open_input(d); }, d / "global_pose.csv", "3 of 3 frames have no pose within");
}

TEST(Sources, NcltFolderWithItsGroundTruth) {
  const fs::path d = fs::path(testing::TempDir()) / "nclt_seq";
  fs::remove_all(d);
  fs::create_directories(d / "velodyne_sync");
  // Two points of NCLT's format: uint16 x y z (0.005 m, -100 m), uint8 intensity, uint8 laser.
  std::string rec;
  for (const std::uint16_t v : {std::uint16_t{20000}, std::uint16_t{20200}}) {
    const std::uint16_t xyz[3] = {v, 20000, 20400};
    rec.append(reinterpret_cast<const char*>(xyz), 6);
    rec += '\x07';
    rec += '\x01';
  }
  for (const char* n : {"1326652795280148", "1326652795380148"}) write_text(d / "velodyne_sync" / (std::string(n) + ".bin"), rec);
  write_text(d / "groundtruth_2012-01-15.csv",
             "1326652795280000,0,0,0,0,0,0\n1326652795330000,nan,nan,nan,nan,nan,nan\n1326652795380000,3,4,0,0,0,1.5\n");
  EXPECT_EQ(dsc::sources::detect_format(d), "nclt");
  const OpenedSource s = open_input(d);
  ASSERT_EQ(s.source->size(), 2u);
  const auto f = s.source->frame(0);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_FLOAT_EQ(f.points[1].x, 1.f);  // 20200 * 0.005 - 100
  EXPECT_FLOAT_EQ(f.points[0].z, 2.f);
  EXPECT_EQ(f.points[0].intensity, 7.f);
  ASSERT_EQ(s.source->trajectory().size(), 2u);
  EXPECT_NEAR((s.source->trajectory().ground_xz(1) - s.source->trajectory().ground_xz(0)).norm(), 5.0, 1e-9);
  EXPECT_EQ(s.info.kind, "nclt");
}

// A KITTI folder that gains SemanticKITTI labels: frames carry them, the fields say so, and the
// id (which keys descriptor caches) changes, so a semantic method never reuses descriptors made
// without them.
TEST(Sources, KittiLabelsAreReadAndChangeTheId) {
  const fs::path dir = fs::path(testing::TempDir()) / "labelled_kitti";
  fs::remove_all(dir);
  fs::create_directories(dir / "velodyne");
  dsc::PointCloud c;
  c.points = {{1, 2, 3, 0}, {4, 5, 6, 0}, {7, 8, 9, 0}};
  for (const char* f : {"000000.bin", "000001.bin"}) dsc::io::write_kitti_bin(dir / "velodyne" / f, c);
  dsc::io::write_poses(dir / "poses.txt", {Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Identity()});
  dsc::io::write_times(dir / "times.txt", {0.0, 0.1});
  const OpenedSource plain = dsc::sources::open_kitti(dir);
  EXPECT_FALSE(plain.source->frame(0).labelled());
  EXPECT_EQ(plain.info.fields.size(), 4u);

  fs::create_directories(dir / "labels");
  for (const char* f : {"000000.label", "000001.label"}) dsc::io::write_labels(dir / "labels" / f, {40, 50, 80});
  const OpenedSource labelled = dsc::sources::open_kitti(dir);
  const dsc::PointCloud f0 = labelled.source->frame(0);
  EXPECT_EQ(f0.labels, (std::vector<std::uint16_t>{40, 50, 80}));
  ASSERT_EQ(labelled.info.fields.size(), 5u);
  EXPECT_EQ(labelled.info.fields.back(), "label:uint32");
  EXPECT_NE(labelled.id, plain.id);
  // A label file that does not match its scan is an error naming it.
  dsc::io::write_labels(dir / "labels" / "000001.label", {40, 50});
  dsc::test::expect_file_error([&] { labelled.source->frame(1); }, dir / "labels" / "000001.label",
                               "2 labels but the scan");
  fs::remove_all(dir);
}

}  // namespace
