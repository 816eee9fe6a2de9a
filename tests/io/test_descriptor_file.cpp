// The descriptor file of `dsc describe --out`: bit-exact round trip, every damaged file refused.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "dsc/atomic_file.hpp"
#include "dsc/descriptor_file.hpp"
#include "io_test_util.hpp"
#include "test_data.hpp"

namespace fs = std::filesystem;
using dsc::test::expect_file_error;
using dsc::test::temp_dir;

namespace {

dsc::io::DescriptorFile sample(std::uint32_t rows, std::uint32_t cols, std::size_t count) {
  dsc::io::DescriptorFile f;
  f.method = "sc";
  for (std::size_t k = 0; k < count; ++k) {
    dsc::Descriptor d;
    d.rows = rows;
    d.cols = cols;
    for (std::uint32_t j = 0; j < rows * cols; ++j) d.values.push_back(std::sin(float(k * 131 + j)) * 1e3f + 1e-7f * float(j));
    f.append(k * 7 + 3, d);
  }
  return f;
}

void expect_same(const dsc::io::DescriptorFile& a, const dsc::io::DescriptorFile& b) {
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.values.size(), b.values.size());
  if (!a.values.empty()) {  // bit-exact
    EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)), 0);
  }
}

}  // namespace

TEST(DescriptorFile, RoundTripIsBitExact) {
  const auto dir = temp_dir("descfile_rt");
  auto f = sample(20, 60, 5);
  f.values[3] = std::numeric_limits<float>::quiet_NaN();  // bytes are kept, whatever they are
  f.values[4] = -0.f;
  f.values[5] = std::numeric_limits<float>::denorm_min();
  dsc::io::write_descriptor_file(dir / "d.dscd", f);
  EXPECT_EQ(fs::file_size(dir / "d.dscd"), 28u + 2u + 5u * (8u + 4u * 1200u));
  const auto g = dsc::io::read_descriptor_file(dir / "d.dscd");
  expect_same(f, g);
  EXPECT_EQ(g.descriptor(2).values, std::vector<float>(f.data(2), f.data(2) + 1200));
  // Writing what was read gives the same bytes.
  dsc::io::write_descriptor_file(dir / "e.dscd", g);
  EXPECT_EQ(dsc::read_file(dir / "d.dscd"), dsc::read_file(dir / "e.dscd"));
}

TEST(DescriptorFile, EmptyAndOneByN) {
  const auto dir = temp_dir("descfile_empty");
  dsc::io::DescriptorFile f;
  f.method = "dsc";
  f.rows = 1;
  f.cols = 256;
  dsc::io::write_descriptor_file(dir / "e.dscd", f);
  expect_same(f, dsc::io::read_descriptor_file(dir / "e.dscd"));
  const auto g = sample(1, 256, 3);
  dsc::io::write_descriptor_file(dir / "g.dscd", g);
  expect_same(g, dsc::io::read_descriptor_file(dir / "g.dscd"));
}

TEST(DescriptorFile, LayoutIsAsDocumented) {
  const auto dir = temp_dir("descfile_layout");
  dsc::io::DescriptorFile f;
  f.method = "m2dp";
  f.rows = 1;
  f.cols = 2;
  f.frames = {0x0102030405060708ull};
  f.values = {1.0f, -2.0f};
  dsc::io::write_descriptor_file(dir / "l.dscd", f);
  const std::string b = dsc::read_file(dir / "l.dscd");
  const unsigned char expected[] = {'D', 'S', 'C', 'D', 1, 0, 0, 0, 4, 0, 0, 0, 'm', '2', 'd', 'p',
                                    1, 0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0,
                                    8, 7, 6, 5, 4, 3, 2, 1, 0, 0, 0x80, 0x3f, 0, 0, 0, 0xc0};
  ASSERT_EQ(b.size(), sizeof expected);
  EXPECT_EQ(std::memcmp(b.data(), expected, sizeof expected), 0);
}

TEST(DescriptorFile, EveryTruncationAndTrailingGarbageIsRefused) {
  const auto dir = temp_dir("descfile_cut");
  dsc::io::write_descriptor_file(dir / "d.dscd", sample(2, 3, 4));
  const std::string bytes = dsc::read_file(dir / "d.dscd");
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    dsc::write_file_atomic(dir / "cut.dscd", bytes.substr(0, n));
    EXPECT_THROW(dsc::io::read_descriptor_file(dir / "cut.dscd"), dsc::Error) << "cut at " << n;
  }
  dsc::write_file_atomic(dir / "cut.dscd", bytes.substr(0, bytes.size() - 1));
  expect_file_error([&] { dsc::io::read_descriptor_file(dir / "cut.dscd"); }, dir / "cut.dscd", "truncated descriptor file");
  dsc::write_file_atomic(dir / "cut.dscd", bytes.substr(0, 10));
  expect_file_error([&] { dsc::io::read_descriptor_file(dir / "cut.dscd"); }, dir / "cut.dscd", "truncated descriptor file");
  dsc::write_file_atomic(dir / "long.dscd", bytes + "x");
  expect_file_error([&] { dsc::io::read_descriptor_file(dir / "long.dscd"); }, dir / "long.dscd", "trailing bytes");
}

TEST(DescriptorFile, BadHeadersAreRefused) {
  const auto dir = temp_dir("descfile_bad");
  dsc::io::write_descriptor_file(dir / "d.dscd", sample(2, 3, 1));
  const std::string good = dsc::read_file(dir / "d.dscd");
  auto patched = [&](std::size_t at, std::uint32_t v) {
    std::string s = good;
    std::memcpy(&s[at], &v, 4);
    dsc::write_file_atomic(dir / "p.dscd", s);
    return dir / "p.dscd";
  };
  std::string s = good;
  s[0] = 'X';
  dsc::write_file_atomic(dir / "m.dscd", s);
  expect_file_error([&] { dsc::io::read_descriptor_file(dir / "m.dscd"); }, dir / "m.dscd", "not a descriptor file");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(4, 2)); }, dir / "p.dscd", "format version 2 is not supported");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(8, 0)); }, dir / "p.dscd", "bad method name length 0");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(8, 1u << 31)); }, dir / "p.dscd", "bad method name length");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(14, 0)); }, dir / "p.dscd", "bad descriptor shape 0x3");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(18, 0xFFFFFFFFu)); }, dir / "p.dscd", "implausible descriptor shape");
  expect_file_error([&] { dsc::io::read_descriptor_file(patched(22, 0xFFFFFFFFu)); }, dir / "p.dscd", "truncated");  // count
  expect_file_error([&] { dsc::io::read_descriptor_file(dir / "none.dscd"); }, dir / "none.dscd", "no such file");
}

TEST(DescriptorFile, WriterRefusesInconsistentData) {
  const auto dir = temp_dir("descfile_w");
  auto f = sample(2, 2, 2);
  f.values.pop_back();
  EXPECT_THROW(dsc::io::write_descriptor_file(dir / "w.dscd", f), dsc::Error);
  EXPECT_FALSE(fs::exists(dir / "w.dscd"));
  dsc::Descriptor other;
  other.rows = 3;
  other.cols = 1;
  other.values = {1, 2, 3};
  auto g = sample(2, 2, 1);
  EXPECT_THROW(g.append(9, other), dsc::Error);
  g.method.clear();
  EXPECT_THROW(dsc::io::write_descriptor_file(dir / "w.dscd", g), dsc::Error);
  EXPECT_TRUE(fs::is_empty(dir));  // no temporaries left behind
}
