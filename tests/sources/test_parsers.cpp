// The byte-level parsers of dsc_sources (dsc/sources/parse.hpp) on hand-made buffers: exact
// values, odd layouts, and every truncation refused with dsc::Error.
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "dsc/error.hpp"
#include "dsc/cloud_formats.hpp"
#include "dsc/io.hpp"
#include "dsc/sources/livox.hpp"
#include "dsc/sources/parse.hpp"

namespace {

using namespace dsc::sources;

// ROS 1 / CDR serialiser of the test messages (little-endian host).
struct Writer {
  bool cdr = false, big = false;
  std::string b;
  void align(std::size_t n) {
    if (cdr)
      while ((b.size() - 4) % n) b.push_back('\0');
  }
  template <typename T>
  void put(T v) {
    align(sizeof(T));
    char tmp[sizeof(T)];
    std::memcpy(tmp, &v, sizeof(T));
    if (big) std::reverse(tmp, tmp + sizeof(T));
    b.append(tmp, sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + (cdr ? 1 : 0)));
    b += s;
    if (cdr) b.push_back('\0');
  }
};

struct Field {
  std::string name;
  std::uint32_t offset;
  std::uint8_t type;
};

std::string message(bool cdr, bool big_cdr, std::uint32_t h, std::uint32_t w, const std::vector<Field>& fields,
                    bool big_data, std::uint32_t step, std::uint32_t row_step, const std::string& data) {
  Writer m;
  m.cdr = cdr;
  m.big = cdr && big_cdr;
  if (cdr) m.b = big_cdr ? std::string("\0\0\0\0", 4) : std::string("\0\1\0\0", 4);
  if (!cdr) m.put<std::uint32_t>(7);  // seq
  m.put<std::int32_t>(12);
  m.put<std::uint32_t>(500000000);
  m.str("velodyne");
  m.put<std::uint32_t>(h);
  m.put<std::uint32_t>(w);
  m.put<std::uint32_t>(static_cast<std::uint32_t>(fields.size()));
  for (const auto& f : fields) {
    m.str(f.name);
    m.put<std::uint32_t>(f.offset);
    m.put<std::uint8_t>(f.type);
    m.put<std::uint32_t>(1);
  }
  m.put<std::uint8_t>(big_data);
  m.put<std::uint32_t>(step);
  m.put<std::uint32_t>(row_step);
  m.put<std::uint32_t>(static_cast<std::uint32_t>(data.size()));
  m.b += data;
  m.put<std::uint8_t>(0);
  return m.b;
}

template <typename T>
void put_raw(std::string& s, std::size_t at, T v, bool big) {
  char tmp[sizeof(T)];
  std::memcpy(tmp, &v, sizeof(T));
  if (big) std::reverse(tmp, tmp + sizeof(T));
  std::memcpy(&s[at], tmp, sizeof(T));
}

// Three points, float64 x y z big-endian at offsets 8/16/0 (z first), uint16 intensity at 24,
// point_step 32; the middle point NaN.
std::string odd_data() {
  std::string d(3 * 32, '\0');
  const double xyz[3][3] = {{1.5, -2.25, 0.125}, {NAN, 0, 0}, {100.0, 200.0, -3.0}};
  for (int p = 0; p < 3; ++p) {
    put_raw<double>(d, 32 * p + 8, xyz[p][0], true);
    put_raw<double>(d, 32 * p + 16, xyz[p][1], true);
    put_raw<double>(d, 32 * p + 0, xyz[p][2], true);
    put_raw<std::uint16_t>(d, 32 * p + 24, static_cast<std::uint16_t>(1000 + p), true);
  }
  return d;
}

const std::vector<Field> kOdd = {{"z", 0, 8}, {"x", 8, 8}, {"y", 16, 8}, {"intensity", 24, 4}};

void expect_odd(const dsc::PointCloud& c) {
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[0].x, 1.5f);
  EXPECT_EQ(c.points[0].y, -2.25f);
  EXPECT_EQ(c.points[0].z, 0.125f);
  EXPECT_EQ(c.points[0].intensity, 1000.f);
  EXPECT_EQ(c.points[1].x, 100.f);
  EXPECT_EQ(c.points[1].z, -3.f);
  EXPECT_EQ(c.points[1].intensity, 1002.f);
}

TEST(Parsers, Ros1PointCloud2Float64BigEndianWithNan) {
  const std::string m = message(false, false, 1, 3, kOdd, true, 32, 96, odd_data());
  const PointCloud2 pc = decode_ros1_pointcloud2(m, "m");
  EXPECT_EQ(pc.stamp, 12.5);
  EXPECT_EQ(pc.frame_id, "velodyne");
  EXPECT_EQ(pointcloud2_fields(pc), (std::vector<std::string>{"z:float64", "x:float64", "y:float64", "intensity:uint16"}));
  expect_odd(pointcloud2_points(pc, "m"));
}

TEST(Parsers, CdrPointCloud2InBothEncapsulations) {
  for (bool big : {false, true}) {
    const std::string m = message(true, big, 1, 3, kOdd, true, 32, 96, odd_data());
    const PointCloud2 pc = decode_cdr_pointcloud2(m, "m");
    EXPECT_EQ(pc.stamp, 12.5);
    expect_odd(pointcloud2_points(pc, "m"));
  }
}

TEST(Parsers, OrganisedCloudHonoursRowStep) {
  // 2 x 2 float32 points, each row padded by 8 bytes.
  std::string d(2 * (2 * 12 + 8), '\0');
  float v = 1;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c)
      for (int k = 0; k < 3; ++k, v += 1) put_raw<float>(d, 32 * r + 12 * c + 4 * k, v, false);
  const std::vector<Field> f = {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}};
  const auto c = pointcloud2_points(decode_ros1_pointcloud2(message(false, false, 2, 2, f, false, 12, 32, d), "m"), "m");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.points[2].x, 7.f);  // row 1 starts at byte 32, not 24
  EXPECT_EQ(c.points[3].z, 12.f);
  EXPECT_EQ(c.points[3].intensity, 0.f);
}

TEST(Parsers, BadPointCloud2IsAnError) {
  const std::vector<Field> noz = {{"x", 0, 7}, {"y", 4, 7}};
  EXPECT_THROW(pointcloud2_points(decode_ros1_pointcloud2(message(false, false, 1, 1, noz, false, 8, 8, std::string(8, '\0')), "m"), "m"),
               dsc::Error);
  const std::vector<Field> ints = {{"x", 0, 5}, {"y", 4, 7}, {"z", 8, 7}};
  EXPECT_THROW(pointcloud2_points(decode_ros1_pointcloud2(message(false, false, 1, 1, ints, false, 12, 12, std::string(12, '\0')), "m"), "m"),
               dsc::Error);
  const std::vector<Field> beyond = {{"x", 0, 7}, {"y", 4, 7}, {"z", 12, 7}};
  EXPECT_THROW(pointcloud2_points(decode_ros1_pointcloud2(message(false, false, 1, 1, beyond, false, 12, 12, std::string(12, '\0')), "m"), "m"),
               dsc::Error);
  const std::vector<Field> ok = {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}};
  EXPECT_THROW(pointcloud2_points(decode_ros1_pointcloud2(message(false, false, 1, 2, ok, false, 12, 24, std::string(23, '\0')), "m"), "m"),
               dsc::Error);  // data one byte short of width x point_step
}

TEST(Parsers, EveryTruncatedMessageIsRefused) {
  for (bool cdr : {false, true}) {
    const std::string m = message(cdr, false, 1, 3, kOdd, true, 32, 96, odd_data());
    for (std::size_t n = 0; n < m.size(); ++n) {
      const std::string_view cut(m.data(), n);
      EXPECT_THROW(cdr ? decode_cdr_pointcloud2(cut, "m") : decode_ros1_pointcloud2(cut, "m"), dsc::Error) << n;
    }
  }
}

TEST(Parsers, PlyBinaryBigEndianSkipsFacesBeforeVertices) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment timestamp 17.25\nelement face 1\nproperty list uchar int vertex_indices\n"
      "element vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty uchar intensity\n"
      "property float nx\nend_header\n";
  s += '\3';
  s += std::string(12, '\0');  // one face of 3 int indices
  for (int p = 0; p < 2; ++p) {
    std::string rec(8 * 3 + 1 + 4, '\0');
    put_raw<double>(rec, 0, 1.0 + p, true);
    put_raw<double>(rec, 8, -2.0, true);
    put_raw<double>(rec, 16, p ? NAN : 0.5, true);
    rec[24] = static_cast<char>(200);
    s += rec;
  }
  double t = 0;
  const auto c = dsc::io::parse_ply(s, "p.ply", &t);
  EXPECT_EQ(t, 17.25);
  ASSERT_EQ(c.size(), 1u);  // the NaN point dropped
  EXPECT_EQ(c.points[0].x, 1.f);
  EXPECT_EQ(c.points[0].y, -2.f);
  EXPECT_EQ(c.points[0].z, 0.5f);
  EXPECT_EQ(c.points[0].intensity, 200.f);
  for (std::size_t n = s.find("end_header") + 11; n < s.size(); ++n)
    EXPECT_THROW(dsc::io::parse_ply(std::string_view(s.data(), n), "p.ply"), dsc::Error) << n;
}

// A list count read from the file that is negative (a signed count type) or fractional is an
// error naming the file, not a size (a fuzzer found a short count of -32768 converted to size_t).
TEST(Parsers, PlyListCountMustBeASize) {
  const std::string header =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list short int vertex_indices\n"
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::string s = header + std::string("\x80\x00", 2) + std::string(12, '\0');  // count -32768
  try {
    dsc::io::parse_ply(s, "neg.ply");
    ADD_FAILURE() << "a negative list count was accepted";
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("neg.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("list count"), std::string::npos) << e.what();
  }
  std::string f = header;
  f.replace(f.find("list short"), 10, "list float");
  std::string half(4, '\0');
  put_raw<float>(half, 0, 1.5f, true);
  EXPECT_THROW(dsc::io::parse_ply(f + half + std::string(12, '\0'), "frac.ply"), dsc::Error);
  // A count of 0 is a face without indices: the vertex after it is read.
  std::string z = header + std::string(2, '\0') + std::string(12, '\0');
  EXPECT_EQ(dsc::io::parse_ply(z, "zero.ply").size(), 1u);
}

// A timestamp comment is read only as a finite number: one that overflows a double (a fuzzer
// found "comment timestamp 06e17357645", which strtod makes infinite) or is not a number gives no
// time, and the scan is read as without one.
TEST(Parsers, PlyTimestampMustBeFinite) {
  const std::string body = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
  for (const char* word : {"06e17357645", "-1e400", "noon"}) {
    double t = -7;
    const auto c = dsc::io::parse_ply(std::string("ply\nformat ascii 1.0\ncomment timestamp ") + word + "\n" + body,
                                      "t.ply", &t);
    EXPECT_EQ(t, -7) << word;  // untouched: no time
    EXPECT_EQ(c.size(), 1u);
  }
  double t = 0;
  dsc::io::parse_ply("ply\nformat ascii 1.0\ncomment timestamp 1e300\n" + body, "t.ply", &t);
  EXPECT_EQ(t, 1e300);
}

TEST(Parsers, PlyAscii) {
  const std::string s =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      "1 2 3\n4 5 6\n";
  const auto c = dsc::io::parse_ply(s, "a.ply");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[1].y, 5.f);
  EXPECT_THROW(dsc::io::parse_ply(s.substr(0, s.size() - 6), "a.ply"), dsc::Error);  // 1 of 2 lines
  EXPECT_THROW(dsc::io::parse_ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "a.ply"),
               dsc::Error);  // no y z
}

TEST(Parsers, TumMulranNclt) {
  const auto tum = parse_tum("# t x y z qx qy qz qw\n1.5 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n", "t.txt");
  ASSERT_EQ(tum.size(), 1u);
  EXPECT_EQ(tum[0].t, 1.5);
  EXPECT_NEAR(tum[0].pose(0, 1), -1.0, 1e-12);  // 90 degrees about z
  EXPECT_EQ(tum[0].pose(2, 3), 3.0);
  EXPECT_THROW(parse_tum("1 2 3\n", "t.txt"), dsc::Error);
  const auto mul = parse_mulran_poses("1566535000123456789,1,0,0,10,0,1,0,20,0,0,1,30\n", "g.csv");
  ASSERT_EQ(mul.size(), 1u);
  EXPECT_NEAR(mul[0].t, 1566535000.123456789, 1e-6);
  EXPECT_EQ(mul[0].pose(1, 3), 20.0);
  const auto nclt = parse_nclt_groundtruth("1326652795280148,1,2,3,0,0,0\n1326652795380148,nan,nan,nan,0,0,0\n", "g.csv");
  ASSERT_EQ(nclt.size(), 1u);  // the NaN row skipped
  EXPECT_NEAR(nclt[0].t, 1326652795.280148, 1e-6);
}

TEST(Parsers, BagAndMcapRecordsRefuseOverruns) {
  std::string rec;
  auto u32 = [&](std::uint32_t v) { rec.append(reinterpret_cast<const char*>(&v), 4); };
  const std::string f = "op=\x02";
  u32(static_cast<std::uint32_t>(4 + f.size()));
  u32(static_cast<std::uint32_t>(f.size()));
  rec += f;
  u32(3);
  rec += "abc";
  const auto r = parse_ros1_records(rec, "b");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].data, "abc");
  EXPECT_EQ(r[0].header[0].name, "op");
  for (std::size_t n = 1; n < rec.size(); ++n) EXPECT_THROW(parse_ros1_records(std::string_view(rec.data(), n), "b"), dsc::Error);
  std::string m(1, '\x05');
  const std::uint64_t len = 4;
  m.append(reinterpret_cast<const char*>(&len), 8);
  m += "wxyz";
  ASSERT_EQ(parse_mcap_records(m, "m").size(), 1u);
  for (std::size_t n = 1; n < m.size(); ++n) EXPECT_THROW(parse_mcap_records(std::string_view(m.data(), n), "m"), dsc::Error);
}

}  // namespace

// ---- Livox CustomMsg ------------------------------------------------------------------------

namespace {

struct LivoxIn {
  std::uint32_t offset_time;
  float x, y, z;
  std::uint8_t reflectivity, tag, line;
};

// A CustomMsg as its .msg definition serialises it (ROS 1 packed; CDR aligned, either endianness).
std::string livox_message(bool cdr, bool big, const std::vector<LivoxIn>& points, std::uint32_t point_num) {
  Writer m;
  m.cdr = cdr;
  m.big = cdr && big;
  if (cdr) m.b = big ? std::string("\0\0\0\0", 4) : std::string("\0\1\0\0", 4);
  if (!cdr) m.put<std::uint32_t>(3);  // seq
  m.put<std::int32_t>(1700000000);
  m.put<std::uint32_t>(250000000);
  m.str("livox_frame");
  m.put<std::uint64_t>(1700000000100000000ull);  // timebase
  m.put<std::uint32_t>(point_num);
  m.put<std::uint8_t>(2);  // lidar_id
  m.b += std::string("\x07\x08\x09", 3);  // rsvd
  m.put<std::uint32_t>(static_cast<std::uint32_t>(points.size()));
  for (const LivoxIn& p : points) {
    m.put(p.offset_time);
    m.put(p.x);
    m.put(p.y);
    m.put(p.z);
    m.put(p.reflectivity);
    m.put(p.tag);
    m.put(p.line);
  }
  return m.b;
}

const std::vector<LivoxIn> kLivox = {{0, 1.5f, -2.25f, 0.125f, 200, 0x10, 0},
                                     {100000, std::nanf(""), 1.f, 1.f, 7, 0, 1},
                                     {4294967295u, -40.f, 3.f, -1.75f, 0, 0x3f, 5}};

}  // namespace

TEST(Parsers, LivoxCustomMsgInEverySerialisation) {
  for (int form = 0; form < 3; ++form) {  // ROS 1, CDR little endian, CDR big endian
    SCOPED_TRACE(form);
    const std::string bytes = livox_message(form > 0, form == 2, kLivox, 3);
    const LivoxCustomMsg m = form == 0 ? decode_ros1_livox_custom(bytes, "m") : decode_cdr_livox_custom(bytes, "m");
    EXPECT_DOUBLE_EQ(m.stamp, 1700000000.25);
    EXPECT_EQ(m.frame_id, "livox_frame");
    EXPECT_EQ(m.timebase, 1700000000100000000ull);
    EXPECT_EQ(m.point_num, 3u);
    EXPECT_EQ(m.lidar_id, 2);
    ASSERT_EQ(m.points.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(m.points[k].offset_time, kLivox[k].offset_time) << k;
      EXPECT_EQ(m.points[k].reflectivity, kLivox[k].reflectivity) << k;
      EXPECT_EQ(m.points[k].tag, kLivox[k].tag) << k;
      EXPECT_EQ(m.points[k].line, kLivox[k].line) << k;
      EXPECT_EQ(m.points[k].y, kLivox[k].y) << k;
    }
    // The scan: the NaN point dropped, intensity = reflectivity.
    const dsc::PointCloud c = livox_points(m);
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c.points[0].x, 1.5f);
    EXPECT_EQ(c.points[0].y, -2.25f);
    EXPECT_EQ(c.points[0].z, 0.125f);
    EXPECT_EQ(c.points[0].intensity, 200.f);
    EXPECT_EQ(c.points[1].x, -40.f);
    EXPECT_EQ(c.points[1].z, -1.75f);
    EXPECT_EQ(c.points[1].intensity, 0.f);
  }
  // CDR pads each point to 4 bytes (its offset_time), ROS 1 packs them: 19 bytes apart.
  EXPECT_EQ(livox_message(false, false, kLivox, 3).size() - livox_message(false, false, {}, 0).size(), 3u * 19);
  EXPECT_EQ(livox_message(true, false, kLivox, 3).size() - livox_message(true, false, {}, 0).size(), 2u * 20 + 19);
  EXPECT_TRUE(is_livox_custom_type("livox_ros_driver/CustomMsg"));
  EXPECT_TRUE(is_livox_custom_type("livox_ros_driver2/CustomMsg"));
  EXPECT_TRUE(is_livox_custom_type("livox_ros_driver2/msg/CustomMsg"));
  EXPECT_FALSE(is_livox_custom_type("livox_ros_driver/CustomPoint"));
}

TEST(Parsers, BadLivoxCustomMsgIsAnError) {
  const std::string ok = livox_message(false, false, kLivox, 3);
  // Every truncation is refused, naming the message.
  for (std::size_t len = 0; len < ok.size(); ++len) {
    try {
      decode_ros1_livox_custom(ok.substr(0, len), "cut");
      ADD_FAILURE() << "accepted a message cut at " << len;
    } catch (const dsc::Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut: truncated Livox CustomMsg message", 0), 0u) << e.what();
    }
  }
  const std::string cdr = livox_message(true, false, kLivox, 3);
  for (std::size_t len = 0; len < cdr.size(); ++len) EXPECT_THROW(decode_cdr_livox_custom(cdr.substr(0, len), "cut"), dsc::Error);
  // point_num that disagrees with the points; a point count the bytes cannot hold (refused
  // before anything is allocated for it).
  try {
    decode_ros1_livox_custom(livox_message(false, false, kLivox, 4), "num");
    ADD_FAILURE();
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("num: Livox CustomMsg: point_num is 4 but the message holds 3 points"), std::string::npos)
        << e.what();
  }
  std::string huge = livox_message(false, false, {}, 0xFFFFFFFFu);
  huge.replace(huge.size() - 4, 4, std::string("\xff\xff\xff\xff", 4));
  try {
    decode_ros1_livox_custom(huge, "huge");
    ADD_FAILURE();
  } catch (const dsc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("huge: truncated Livox CustomMsg message: 4294967295 points need"), std::string::npos)
        << e.what();
  }
}
