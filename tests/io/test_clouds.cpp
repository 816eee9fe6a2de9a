// PCD, NCLT, plain float32 scans, SemanticKITTI labels, read_cloud.
#include <sys/stat.h>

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

namespace {

fs::path other(const std::string& f) { return shared_data() / "other_sensors" / f; }

template <typename T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string pcd_header(const std::string& fields, const std::string& size, const std::string& type,
                       const std::string& count, std::size_t width, std::size_t height, std::size_t points,
                       const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " +
         type + "\nCOUNT " + count + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(points) + "\nDATA " + data + "\n";
}

// The common layout: x y z intensity float32.
std::string xyzi_binary(const std::vector<dsc::Point>& pts, std::size_t points) {
  std::string s = pcd_header("x y z intensity", "4 4 4 4", "F F F F", "1 1 1 1", points, 1, points, "binary");
  s.append(reinterpret_cast<const char*>(pts.data()), pts.size() * sizeof(dsc::Point));
  return s;
}

}  // namespace

// ---- real data ---------------------------------------------------------------------------------

TEST(CloudsReal, Vlp16BinaryPcdOrganisedWithNaNsAndTrailingBytes) {
  DSC_REQUIRE_SHARED_DATA();
  // 32 000 records (+ 3 908 trailing bytes that are not points); the NaN records are dropped.
  const auto c = dsc::io::read_pcd(other("vlp16_lidar_iris") / "16line.pcd");
  EXPECT_EQ(c.size(), 25207u);
  EXPECT_EQ(dsc::io::read_pcd(other("vlp16_lidar_iris") / "16line_1.pcd").size(), 26204u);
  EXPECT_EQ(dsc::io::read_cloud(other("vlp16_lidar_iris") / "16line_2.pcd").size(), 26017u);
  for (const auto& p : c.points) {
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    ASSERT_LT(std::hypot(p.x, p.y), 150.f);
  }
}

TEST(CloudsReal, Hdl64AsciiPcd) {
  DSC_REQUIRE_SHARED_DATA();
  const auto c = dsc::io::read_pcd(other("vlp16_lidar_iris") / "64line.pcd");
  ASSERT_EQ(c.size(), 120776u);
  EXPECT_FLOAT_EQ(c.points[0].x, 66.433998f);
  EXPECT_FLOAT_EQ(c.points[0].y, 0.035999998f);
  EXPECT_FLOAT_EQ(c.points[0].z, 2.4560001f);
  EXPECT_EQ(c.points[0].intensity, 0.f);
}

TEST(CloudsReal, NcltScan) {
  DSC_REQUIRE_SHARED_DATA();
  const auto c = dsc::io::read_nclt_bin(other("nclt") / "1326652795280148.bin");
  ASSERT_EQ(c.size(), 23546u);
  float max_r = 0.f;
  for (const auto& p : c.points) {
    max_r = std::max(max_r, std::hypot(p.x, p.y));
    ASSERT_GE(p.z, -30.f);
    ASSERT_LE(p.z, 10.f);
    ASSERT_GE(p.intensity, 0.f);
    ASSERT_LE(p.intensity, 255.f);
  }
  EXPECT_GT(max_r, 20.f);   // an outdoor HDL-32E scan reaches tens of metres
  EXPECT_LT(max_r, 110.f);  // and never beyond the sensor's range
}

TEST(CloudsReal, NuscenesFiveFields) {
  DSC_REQUIRE_SHARED_DATA();
  const auto path = other("nuscenes") / "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin";
  const auto c = dsc::io::read_float_bin(path, 5);
  EXPECT_EQ(c.size(), 34688u);
  const auto d = dsc::io::read_cloud(path);  // ".pcd.bin" is nuScenes' 5-field layout
  ASSERT_EQ(d.size(), c.size());
  EXPECT_EQ(std::memcmp(d.points.data(), c.points.data(), c.size() * sizeof(dsc::Point)), 0);
}

TEST(CloudsReal, OusterThreeFields) {
  DSC_REQUIRE_SHARED_DATA();
  const std::size_t expected[3] = {25109, 20061, 24649};
  for (int k = 0; k < 3; ++k) {
    const auto name = "_0" + std::to_string(k) + ".bin";
    const auto raw = dsc::io::read_float_bin(other("ouster_newer_college") / ("raw" + name), 3);
    EXPECT_EQ(raw.size(), expected[k]);
    EXPECT_EQ(dsc::io::read_float_bin(other("ouster_newer_college") / ("deskewed" + name), 3).size(), expected[k]);
    EXPECT_EQ(raw.points[0].intensity, 0.f);
  }
}

TEST(CloudsReal, SemanticKittiLabelsMatchTheScan) {
  DSC_REQUIRE_SHARED_DATA();
  const auto seq = shared_data() / "kitti" / "sequences" / "08";
  for (const char* f : {"000720", "001500"}) {
    const auto scan = seq / "velodyne" / (std::string(f) + ".bin");
    const auto labels = dsc::io::read_labels(seq / "labels" / (std::string(f) + ".label"));
    EXPECT_EQ(labels.size(), fs::file_size(scan) / 16);
    EXPECT_EQ(labels.size(), dsc::io::read_kitti_bin(scan).size());
    std::size_t car = 0;  // SemanticKITTI class 10 "car": a street scene has some
    for (auto l : labels) car += (l & 0xFFFFu) == 10;
    EXPECT_GT(car, 100u);
    // The labelled reader: the same points, the low 16 bits as PointCloud::labels.
    const auto cloud = dsc::io::read_labelled_kitti_bin(scan, seq / "labels" / (std::string(f) + ".label"));
    ASSERT_EQ(cloud.labels.size(), labels.size());
    EXPECT_TRUE(cloud.labelled());
    for (std::size_t k = 0; k < labels.size(); ++k) ASSERT_EQ(cloud.labels[k], labels[k] & 0xFFFFu) << k;
  }
  // The sparse 08 folder hands its labels to the frame source.
  const dsc::io::KittiSequence s08(seq, {true});
  ASSERT_EQ(s08.size(), 2u);
  EXPECT_TRUE(s08.frame(0).labelled());
  EXPECT_EQ(s08.frame(1).size(), dsc::io::read_kitti_bin(s08.frame_path(1)).size());
}

// ---- PCD on hand-made files --------------------------------------------------------------------

TEST(Pcd, BinaryMixedTypesPaddingAndFieldOrder) {
  // Record: intensity u8 | pad (4 x u8) | z f64 | y f32 | x i16 | rgb f32 : 1 + 4 + 8 + 4 + 2 + 4 = 23 bytes.
  const auto dir = temp_dir("pcd_mixed");
  std::string s = pcd_header("intensity _ z y x rgb", "1 1 8 4 2 4", "U U F F I F", "1 4 1 1 1 1", 3, 1, 3, "binary");
  const double zs[3] = {0.5, -1.25, 3.0};
  const float ys[3] = {1.5f, 2.5f, -3.5f};
  const std::int16_t xs[3] = {-7, 300, 12};
  for (int i = 0; i < 3; ++i) {
    put<std::uint8_t>(s, static_cast<std::uint8_t>(200 + i));
    for (int k = 0; k < 4; ++k) put<std::uint8_t>(s, 0xAB);
    put(s, zs[i]);
    put(s, ys[i]);
    put(s, xs[i]);
    put(s, 123.f);
  }
  s += "trailing junk";
  dsc::write_file_atomic(dir / "m.pcd", s);
  const auto c = dsc::io::read_pcd(dir / "m.pcd");
  ASSERT_EQ(c.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c.points[i].x, float(xs[i]));
    EXPECT_EQ(c.points[i].y, ys[i]);
    EXPECT_EQ(c.points[i].z, float(zs[i]));
    EXPECT_EQ(c.points[i].intensity, float(200 + i));
  }
}

TEST(Pcd, OrganisedBinaryDropsNaNsAndHonoursPoints) {
  const auto dir = temp_dir("pcd_org");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<dsc::Point> pts = {{1, 2, 3, 4}, {nan, nan, nan, 0}, {5, 6, 7, 8}, {9, 10, 11, 12}, {nan, 1, 1, 1}, {13, 14, 15, 16}};
  std::string s = pcd_header("x y z intensity", "4 4 4 4", "F F F F", "1 1 1 1", 3, 2, 6, "binary");
  s.append(reinterpret_cast<const char*>(pts.data()), pts.size() * sizeof(dsc::Point));
  s.append(100, '\x7f');  // bytes after the POINTS records are not points
  dsc::write_file_atomic(dir / "o.pcd", s);
  const auto c = dsc::io::read_pcd(dir / "o.pcd");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.points[1].x, 5.f);
  EXPECT_EQ(c.points[3].intensity, 16.f);
}

TEST(Pcd, AsciiAnyOrderNoIntensityNaNAndCount) {
  const auto dir = temp_dir("pcd_ascii");
  // z first, a 2-element normal, no intensity; "nan" rows dropped; blank line tolerated; extra lines after POINTS ignored.
  std::string s = pcd_header("z normal x y", "4 4 4 4", "F F F F", "1 2 1 1", 4, 1, 4, "ascii");
  s += "3 0.1 0.2 1 2\r\n-1e-2 0 0 +4.5 5\n\nnan 0 0 1 1\n7 0 0 8 9\n100 100 100 100 100\n";
  dsc::write_file_atomic(dir / "a.pcd", s);
  const auto c = dsc::io::read_pcd(dir / "a.pcd");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.points[0].x, 1.f);
  EXPECT_EQ(c.points[0].y, 2.f);
  EXPECT_EQ(c.points[0].z, 3.f);
  EXPECT_EQ(c.points[0].intensity, 0.f);
  EXPECT_EQ(c.points[1].x, 4.5f);
  EXPECT_EQ(c.points[1].z, -0.01f);
  EXPECT_EQ(c.points[2].y, 9.f);
}

TEST(Pcd, PointsZeroAndMissingPointsLine) {
  const auto dir = temp_dir("pcd_zero");
  dsc::write_file_atomic(dir / "z.pcd", xyzi_binary({}, 0));
  EXPECT_TRUE(dsc::io::read_pcd(dir / "z.pcd").empty());
  // No POINTS line: WIDTH x HEIGHT.
  dsc::write_file_atomic(dir / "w.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 2\nDATA ascii\n1 2 3\n4 5 6\n");
  EXPECT_EQ(dsc::io::read_pcd(dir / "w.pcd").size(), 2u);
}

TEST(PcdErrors, TruncatedBinary) {
  const auto dir = temp_dir("pcd_trunc");
  std::vector<dsc::Point> pts(10, dsc::Point{1, 2, 3, 4});
  std::string s = xyzi_binary(pts, 10);
  s.resize(s.size() - 5);
  dsc::write_file_atomic(dir / "t.pcd", s);
  expect_file_error([&] { dsc::io::read_pcd(dir / "t.pcd"); }, dir / "t.pcd", "truncated PCD: POINTS 10 needs 160 bytes");
}

TEST(PcdErrors, PointsLargerThanData) {
  const auto dir = temp_dir("pcd_points");
  std::vector<dsc::Point> pts(3, dsc::Point{1, 2, 3, 4});
  dsc::write_file_atomic(dir / "b.pcd", xyzi_binary(pts, 4));
  expect_file_error([&] { dsc::io::read_pcd(dir / "b.pcd"); }, dir / "b.pcd", "POINTS 4 needs 64 bytes");
  dsc::write_file_atomic(dir / "a.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 5, 1, 5, "ascii") + "1 2 3\n4 5 6\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "a.pcd"); }, dir / "a.pcd", "POINTS 5 but only 2 data lines");
  // An absurd POINTS is a clear error, not an allocation failure.
  const std::size_t huge = std::size_t{1} << 62;
  dsc::write_file_atomic(dir / "h.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", huge, 1, huge, "ascii") + "1 2 3\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "h.pcd"); }, dir / "h.pcd", "but only 1 data lines");
  dsc::write_file_atomic(dir / "hb.pcd", xyzi_binary(pts, huge));
  expect_file_error([&] { dsc::io::read_pcd(dir / "hb.pcd"); }, dir / "hb.pcd", "needs more than 2^64 bytes");
}

TEST(PcdErrors, UnsupportedAndMalformed) {
  const auto dir = temp_dir("pcd_bad");
  dsc::write_file_atomic(dir / "c.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, 1, 1, "binary_compressed") + "xxxx");
  expect_file_error([&] { dsc::io::read_pcd(dir / "c.pcd"); }, dir / "c.pcd", "binary_compressed is unsupported");
  dsc::write_file_atomic(dir / "n.pcd", pcd_header("a b c", "4 4 4", "F F F", "1 1 1", 1, 1, 1, "ascii") + "1 2 3\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "n.pcd"); }, dir / "n.pcd", "no x y z fields");
  dsc::write_file_atomic(dir / "s.pcd", pcd_header("x y z", "4 4", "F F F", "1 1 1", 1, 1, 1, "ascii") + "1 2 3\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "s.pcd"); }, dir / "s.pcd", "SIZE has 2 values for 3 FIELDS");
  dsc::write_file_atomic(dir / "t.pcd", pcd_header("x y z", "4 4 2", "F F F", "1 1 1", 1, 1, 1, "ascii") + "1 2 3\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "t.pcd"); }, dir / "t.pcd", "unsupported TYPE F with SIZE 2");
  dsc::write_file_atomic(dir / "l.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, 1, 2, "ascii") + "1 2 3\n1 2\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "l.pcd"); }, dir / "l.pcd", "PCD line 13: expected 3 values, found 2");
  dsc::write_file_atomic(dir / "v.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, 1, 1, "ascii") + "1 2 abc\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "v.pcd"); }, dir / "v.pcd", "'abc' is not a number");
  dsc::write_file_atomic(dir / "x.pcd", "hello world\n");
  expect_file_error([&] { dsc::io::read_pcd(dir / "x.pcd"); }, dir / "x.pcd", "no DATA line");
  expect_file_error([&] { dsc::io::read_pcd(dir / "missing.pcd"); }, dir / "missing.pcd", "no such file");
}

// Without POINTS, WIDTH x HEIGHT is the count: a product that wraps is an error, not 0 or 2
// points read with success.
TEST(PcdErrors, WidthTimesHeightOverflow) {
  const auto dir = temp_dir("pcd_wrap");
  for (const char* wh : {"WIDTH 4294967296\nHEIGHT 4294967296\n", "WIDTH 9223372036854775809\nHEIGHT 2\n"}) {
    dsc::write_file_atomic(dir / "w.pcd", std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n") + wh + "DATA ascii\n1 2 3\n4 5 6\n");
    expect_file_error([&] { dsc::io::read_pcd(dir / "w.pcd"); }, dir / "w.pcd", "overflows a point count");
  }
}

// A FIFO or a device given as a scan is refused at once instead of waiting for a writer.
TEST(ReadCloud, FifosAndDevicesAreRefused) {
  const auto dir = temp_dir("cloud_fifo");
  ASSERT_EQ(::mkfifo((dir / "000000.bin").c_str(), 0600), 0);
  expect_file_error([&] { dsc::io::read_kitti_bin(dir / "000000.bin"); }, dir / "000000.bin", "a FIFO, not a regular file");
  ASSERT_EQ(::mkfifo((dir / "s.pcd").c_str(), 0600), 0);
  expect_file_error([&] { dsc::io::read_cloud(dir / "s.pcd"); }, dir / "s.pcd", "a FIFO, not a regular file");
  ASSERT_EQ(::mkfifo((dir / "poses.txt").c_str(), 0600), 0);
  expect_file_error([&] { dsc::io::read_poses(dir / "poses.txt"); }, dir / "poses.txt", "a FIFO, not a regular file");
  expect_file_error([&] { dsc::io::read_kitti_bin("/dev/zero"); }, "/dev/zero", "a device, not a regular file");
}

// ---- other binary layouts ----------------------------------------------------------------------

TEST(NcltBin, DecodesScaleAndOffsetExactly) {
  const auto dir = temp_dir("nclt");
  std::string s;
  const std::uint16_t raw[2][3] = {{20000, 0, 65535}, {20200, 19000, 20001}};
  for (int i = 0; i < 2; ++i) {
    for (auto v : raw[i]) put(s, v);
    put<std::uint8_t>(s, static_cast<std::uint8_t>(17 + i));
    put<std::uint8_t>(s, 31);
  }
  dsc::write_file_atomic(dir / "n.bin", s);
  const auto c = dsc::io::read_nclt_bin(dir / "n.bin");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FLOAT_EQ(c.points[0].x, 0.f);
  EXPECT_FLOAT_EQ(c.points[0].y, -100.f);
  EXPECT_FLOAT_EQ(c.points[0].z, 227.675f);
  EXPECT_FLOAT_EQ(c.points[1].x, 1.f);
  EXPECT_FLOAT_EQ(c.points[1].y, -5.f);
  EXPECT_NEAR(c.points[1].z, 0.005f, 1e-5f);
  EXPECT_EQ(c.points[1].intensity, 18.f);
  s.push_back('x');
  dsc::write_file_atomic(dir / "bad.bin", s);
  expect_file_error([&] { dsc::io::read_nclt_bin(dir / "bad.bin"); }, dir / "bad.bin", "size 17 is not a multiple of 8-byte records");
}

TEST(FloatBin, FieldsAndErrors) {
  const auto dir = temp_dir("floatbin");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float five[3][5] = {{1, 2, 3, 4, 5}, {nan, 0, 0, 0, 0}, {6, 7, 8, 9, 10}};
  dsc::write_file_atomic(dir / "f5.bin", std::string(reinterpret_cast<const char*>(five), sizeof five));
  const auto c5 = dsc::io::read_float_bin(dir / "f5.bin", 5);
  ASSERT_EQ(c5.size(), 2u);
  EXPECT_EQ(c5.points[1].x, 6.f);
  EXPECT_EQ(c5.points[1].intensity, 9.f);
  const auto c3 = dsc::io::read_float_bin(dir / "f5.bin", 3);  // 60 bytes = 5 records of 3
  ASSERT_EQ(c3.size(), 4u);                                    // one has the NaN
  EXPECT_EQ(c3.points[0].intensity, 0.f);
  expect_file_error([&] { dsc::io::read_float_bin(dir / "f5.bin", 4); }, dir / "f5.bin", "size 60 is not a multiple of 16-byte records");
  expect_file_error([&] { dsc::io::read_float_bin(dir / "f5.bin", 2); }, dir / "f5.bin", "at least 3 fields");
}

TEST(Labels, SizeMustBeAMultipleOf4) {
  const auto dir = temp_dir("labels");
  const std::uint32_t l[3] = {10, (7u << 16) | 40u, 0};
  dsc::write_file_atomic(dir / "a.label", std::string(reinterpret_cast<const char*>(l), sizeof l));
  EXPECT_EQ(dsc::io::read_labels(dir / "a.label"), (std::vector<std::uint32_t>{10, (7u << 16) | 40u, 0}));
  dsc::write_file_atomic(dir / "b.label", "abcdef");
  expect_file_error([&] { dsc::io::read_labels(dir / "b.label"); }, dir / "b.label", "size 6 is not a multiple of 4-byte records");
}

TEST(Labels, LabelledScanDropsNonFinitePointsWithTheirLabels) {
  const auto dir = temp_dir("labelled");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<dsc::Point> pts = {{1, 2, 3, 4}, {nan, 0, 0, 0}, {5, 6, 7, 8}};
  dsc::write_file_atomic(dir / "a.bin", std::string(reinterpret_cast<const char*>(pts.data()), pts.size() * 16));
  dsc::io::write_labels(dir / "a.label", {40, 10, 50});
  const auto c = dsc::io::read_labelled_kitti_bin(dir / "a.bin", dir / "a.label");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.labels, (std::vector<std::uint16_t>{40, 50}));
  EXPECT_EQ(c.points[1].x, 5.f);
  EXPECT_EQ(dsc::io::read_labels(dir / "a.label"), (std::vector<std::uint32_t>{40, 10, 50}));
  dsc::io::write_labels(dir / "b.label", {40, 10});
  expect_file_error([&] { dsc::io::read_labelled_kitti_bin(dir / "a.bin", dir / "b.label"); }, dir / "b.label",
                    "2 labels but the scan");
}

TEST(ReadCloud, DispatchesByExtension) {
  const auto dir = temp_dir("readcloud");
  std::vector<dsc::Point> pts = {{1, 2, 3, 4}, {5, 6, 7, 8}};
  dsc::write_file_atomic(dir / "a.PCD", xyzi_binary(pts, 2));
  EXPECT_EQ(dsc::io::read_cloud(dir / "a.PCD").size(), 2u);
  dsc::io::write_kitti_bin(dir / "b.bin", {pts});
  EXPECT_EQ(dsc::io::read_cloud(dir / "b.bin").points[1].z, 7.f);
  dsc::write_file_atomic(dir / "c.xyz", "1 2 3\n");
  expect_file_error([&] { dsc::io::read_cloud(dir / "c.xyz"); }, dir / "c.xyz", "unknown point cloud extension");
}
