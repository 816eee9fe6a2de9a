// What a recording cannot make the readers do: decompress a chunk, a ROS 2 message or a ROS 2
// storage file beyond the size limits (decompression bombs, written here by hand), wait on a FIFO named like a recording or a scan,
// or run a query of a .db3 whose `messages` is a (recursive) view.
#include <sqlite3.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "../io/io_test_util.hpp"
#include "dsc/byte_order.hpp"
#include "dsc/io.hpp"
#include "dsc/sources.hpp"

namespace {

namespace fs = std::filesystem;
using dsc::sources::InputOptions;
using dsc::sources::open_input;

const fs::path kFx = DSC_SOURCES_FIXTURES;
constexpr std::uint64_t kBomb = std::uint64_t{3} << 29;  // 1.5 GiB
constexpr std::uint64_t kSmall = 9 * 131072;             // whole 9-byte MCAP records of zeros

fs::path temp(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / "dsc_bounds";
  fs::create_directories(dir);
  return dir / name;
}

// A zstd frame of `n` zero bytes made of RLE blocks (4 bytes per 128 KiB): 1.5 GiB in 49 KB.
// Its header states the content size; a 128 KiB window, so any decoder streams it.
std::string zstd_zeros(std::uint64_t n) {
  std::string f;
  dsc::append_bytes<std::uint32_t>(f, 0xFD2FB528u);
  f += '\xC0';  // frame header: an 8-byte content size, not single-segment, no checksum, no dictionary
  f += '\x38';  // window descriptor: 2^17 bytes
  dsc::append_bytes<std::uint64_t>(f, n);
  do {
    const std::uint64_t len = std::min<std::uint64_t>(n, 131072);
    n -= len;
    const std::uint32_t header = (n == 0 ? 1u : 0u) | (1u << 1) | static_cast<std::uint32_t>(len << 3);  // RLE block
    f.append(reinterpret_cast<const char*>(&header), 3);
    f += '\0';
  } while (n > 0);
  return f;
}

// The same zeros in a frame whose header states no content size (what a streaming compressor
// writes): only the decoder's output tells how much it holds.
std::string zstd_zeros_unsized(std::uint64_t n) {
  std::string f = zstd_zeros(n);
  f.erase(4, 10);                // the frame header byte, the window descriptor and the 8-byte size
  f.insert(4, "\x00\x38", 2);  // no content size, not single-segment, a 2^17-byte window
  return f;
}

std::string mcap_record(std::uint8_t op, const std::string& content) {
  std::string r(1, static_cast<char>(op));
  dsc::append_bytes<std::uint64_t>(r, content.size());
  return r + content;
}

std::string mcap_string(const std::string& s) {
  std::string r;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(s.size()));
  return r + s;
}

// An MCAP file of one zstd chunk declaring `declared` uncompressed bytes, holding `frame`.
fs::path write_mcap(const std::string& name, std::uint64_t declared, const std::string& frame) {
  const std::string magic("\x89MCAP0\r\n", 8);
  std::string chunk;
  dsc::append_bytes<std::uint64_t>(chunk, 0);
  dsc::append_bytes<std::uint64_t>(chunk, 0);
  dsc::append_bytes<std::uint64_t>(chunk, declared);
  dsc::append_bytes<std::uint32_t>(chunk, 0);
  chunk += mcap_string("zstd");
  dsc::append_bytes<std::uint64_t>(chunk, frame.size());
  chunk += frame;
  std::string footer;
  dsc::append_bytes<std::uint64_t>(footer, 0);
  dsc::append_bytes<std::uint64_t>(footer, 0);
  dsc::append_bytes<std::uint32_t>(footer, 0);
  const std::string file = magic + mcap_record(0x01, mcap_string("ros2") + mcap_string("dsc-test")) + mcap_record(0x06, chunk) +
                           mcap_record(0x0F, std::string(4, '\0')) + mcap_record(0x02, footer) + magic;
  const fs::path p = temp(name);
  std::ofstream(p, std::ios::binary) << file;
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(Bounds, ZstdBombIsRefusedByItsDeclaredSizeBeforeDecompressing) {
  const std::string frame = zstd_zeros(kBomb);
  EXPECT_LT(frame.size(), 50000u);
  // The frame is real zstd: a small one decompresses to its zeros (9-byte records of no known
  // op), so the file opens as far as finding no LiDAR topic.
  const fs::path ok = write_mcap("zeros.mcap", kSmall, zstd_zeros(kSmall));
  dsc::test::expect_file_error([&] { open_input(ok); }, ok, "no LiDAR topic (sensor_msgs/PointCloud2 or Livox CustomMsg)");
  const fs::path bomb = write_mcap("bomb.mcap", kBomb, frame);
  dsc::test::expect_file_error([&] { open_input(bomb); }, bomb,
                               "chunk 0 (at offset 37) declares 1610612736 bytes uncompressed, more than the limit of "
                               "268435456 bytes a chunk");
  // The limit is the caller's: the small chunk is refused below its size.
  InputOptions o;
  o.max_chunk_bytes = kSmall - 1;
  dsc::test::expect_file_error([&] { open_input(ok, o); }, ok, "declares 1179648 bytes uncompressed, more than the limit of 1179647");
}

TEST(Bounds, ChunkDecompressingToMoreThanItDeclaresIsStoppedAtTheDeclaredSize) {
  // Declares 1.1 MiB, holds 1.5 GiB: the decoder stops one byte past the declared size.
  const fs::path lie = write_mcap("lie.mcap", kSmall, zstd_zeros(kBomb));
  dsc::test::expect_file_error([&] { open_input(lie); }, lie,
                               "chunk 0 (at offset 37): zstd data decompresses to more than the 1179648 bytes its header says");
}

// A ROS 1 bag record: header fields (name=value, each length-prefixed), then the data.
using Fields = std::vector<std::pair<std::string, std::string>>;

std::string bag_fields(const Fields& fields) {
  std::string h;
  for (const auto& [k, v] : fields) {
    dsc::append_bytes<std::uint32_t>(h, static_cast<std::uint32_t>(k.size() + 1 + v.size()));
    h += k + "=" + v;
  }
  return h;
}

std::string bag_record(const Fields& fields, const std::string& data) {
  const std::string h = bag_fields(fields);
  std::string r;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(h.size()));
  r += h;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(data.size()));
  return r + data;
}

template <typename T>
std::string le(T v) {
  std::string s;
  dsc::append_bytes<T>(s, v);
  return s;
}

// A ROS 1 bag (format 2.0) of one PointCloud2 connection and one chunk whose header declares
// `declared` bytes of codec `codec`, holding `data`; its index says one message at offset 0.
fs::path write_bag(const std::string& name, const std::string& codec, std::uint32_t declared, const std::string& data) {
  const std::string magic = "#ROSBAG V2.0\n";
  const std::uint64_t chunk_pos = magic.size() + 4096;
  std::string body = bag_record({{"op", le<std::uint8_t>(5)}, {"compression", codec}, {"size", le(declared)}}, data);
  body += bag_record({{"op", le<std::uint8_t>(4)}, {"ver", le<std::uint32_t>(1)}, {"conn", le<std::uint32_t>(0)}, {"count", le<std::uint32_t>(1)}},
                     le<std::uint64_t>(0) + le<std::uint32_t>(0));
  const std::uint64_t index_pos = chunk_pos + body.size();
  body += bag_record({{"op", le<std::uint8_t>(7)}, {"conn", le<std::uint32_t>(0)}, {"topic", "/points"}},
                     bag_fields({{"topic", "/points"}, {"type", "sensor_msgs/PointCloud2"}}));
  body += bag_record({{"op", le<std::uint8_t>(6)}, {"ver", le<std::uint32_t>(1)}, {"chunk_pos", le(chunk_pos)},
                      {"start_time", le<std::uint64_t>(0)}, {"end_time", le<std::uint64_t>(0)}, {"count", le<std::uint32_t>(1)}},
                     le<std::uint32_t>(0) + le<std::uint32_t>(1));
  const Fields bag_header{
      {"op", le<std::uint8_t>(3)}, {"index_pos", le(index_pos)}, {"conn_count", le<std::uint32_t>(1)}, {"chunk_count", le<std::uint32_t>(1)}};
  // The bag header record is padded with spaces to 4096 bytes, as rosbag writes it.
  const std::string head = bag_record(bag_header, std::string(4096 - bag_record(bag_header, "").size(), ' '));
  const fs::path p = temp(name);
  std::ofstream(p, std::ios::binary) << magic << head << body;
  return p;
}

TEST(Bounds, BagChunksAboveTheLimitAreRefusedAtOpening) {
  for (const char* codec : {"lz4", "bz2"}) {
    const fs::path big = write_bag(std::string("big_") + codec + ".bag", codec, 600u << 20, "not decompressed");
    dsc::test::expect_file_error([&] { open_input(big); }, big,
                                 "chunk 0 (at offset 4109) declares 629145600 bytes uncompressed, more than the limit of 268435456");
    // Under a higher limit the same bag is read as far as decompressing that chunk.
    InputOptions o;
    o.max_chunk_bytes = std::uint64_t{1} << 30;
    dsc::test::expect_file_error([&] { open_input(big, o); }, big, std::string("chunk 0 (at offset 4109): ") + codec + " data");
  }
  if (!fs::exists(kFx / "bag_lz4.bag")) GTEST_SKIP() << "no fixtures in " << kFx;
  for (const char* name : {"bag_lz4.bag", "bag_bz2.bag"}) {
    // The first chunk's header claims 600 MiB (its `size` field: length 9, "size=", u32).
    std::string bytes = slurp(kFx / name);
    const std::string key("\x09\0\0\0size=", 9);
    const auto at = bytes.find(key);
    ASSERT_NE(at, std::string::npos) << name;
    const std::uint32_t claim = 600u << 20;
    std::memcpy(&bytes[at + key.size()], &claim, 4);
    const fs::path big = temp(std::string("big_") + name);
    std::ofstream(big, std::ios::binary) << bytes;
    dsc::test::expect_file_error([&] { open_input(big); }, big, "declares 629145600 bytes uncompressed, more than the limit");
  }
  InputOptions o;
  o.max_chunk_bytes = 1000;
  for (const char* name : {"bag_lz4.bag", "zstd.mcap", "lz4.mcap"})
    dsc::test::expect_file_error([&] { open_input(kFx / name, o); }, kFx / name, "more than the limit of 1000 bytes a chunk");
  EXPECT_GT(open_input(kFx / "bag_lz4.bag").source->size(), 0u);  // the default limit reads it
}

TEST(Bounds, FifosNamedLikeRecordingsOrScansAreRefusedNotWaitedOn) {
  for (const char* name : {"fifo.bag", "fifo.mcap", "fifo.db3", "fifo.bin", "fifo.pcd"}) {
    const fs::path f = temp(name);
    fs::remove(f);
    ASSERT_EQ(::mkfifo(f.c_str(), 0600), 0) << f;
    dsc::test::expect_file_error([&] { open_input(f); }, f, "is a FIFO, not a regular file");
  }
  dsc::PointCloud cloud;
  cloud.points = {{1, 2, 3, 0.5f}, {4, 5, 6, 0.25f}};
  // A KITTI folder, a folder of scans and a ROS 2 bag folder each with one FIFO among its files.
  const fs::path kitti = temp("kitti"), scans = temp("scans"), ros2 = temp("ros2");
  for (const auto& d : {kitti / "velodyne", scans, ros2}) {
    fs::remove_all(d);
    fs::create_directories(d);
  }
  for (const auto& d : {kitti / "velodyne", scans}) {
    dsc::io::write_kitti_bin(d / "000000.bin", cloud);
    ASSERT_EQ(::mkfifo((d / "000003.bin").c_str(), 0600), 0);
  }
  std::ofstream(ros2 / "metadata.yaml") << "rosbag2_bagfile_information:\n";
  ASSERT_EQ(::mkfifo((ros2 / "ros2_0.db3").c_str(), 0600), 0);
  dsc::test::expect_file_error([&] { open_input(kitti); }, kitti / "velodyne" / "000003.bin", "000003.bin: is a FIFO, not a regular file");
  dsc::test::expect_file_error([&] { open_input(scans); }, scans / "000003.bin", "000003.bin: is a FIFO, not a regular file");
  dsc::test::expect_file_error([&] { open_input(ros2); }, ros2 / "ros2_0.db3", "ros2_0.db3: is a FIFO, not a regular file");
}

// A .db3 whose `table` is a view, the other one a table (both of the ROS 2 layout).
fs::path db3_with_view(const std::string& name, const std::string& view) {
  const fs::path p = temp(name);
  fs::remove(p);
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  const std::string recursive = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) ";
  const std::string topics = view == "topics"
                                 ? "CREATE VIEW topics AS " + recursive +
                                       "SELECT x AS id, 'p' AS name, 'sensor_msgs/msg/PointCloud2' AS type, 'cdr' AS serialization_format FROM c;"
                                 : "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);"
                                   "INSERT INTO topics VALUES (1, '/points', 'sensor_msgs/msg/PointCloud2', 'cdr');";
  const std::string messages = view == "messages"
                                   ? "CREATE VIEW messages AS " + recursive + "SELECT x AS id, 1 AS topic_id, x AS timestamp, zeroblob(4) AS data FROM c;"
                                   : "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);";
  EXPECT_EQ(sqlite3_exec(db, (topics + messages).c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_close(db);
  return p;
}

TEST(Bounds, Db3WhoseMessagesOrTopicsAreViewsIsRefused) {
  const fs::path m = db3_with_view("view_messages.db3", "messages");
  dsc::test::expect_file_error([&] { open_input(m); }, m, "'messages' is a view, not a table");
  const fs::path t = db3_with_view("view_topics.db3", "topics");
  dsc::test::expect_file_error([&] { open_input(t); }, t, "'topics' is a view, not a table");
  // Both tables (no messages): the same layout opens, with no PointCloud2 message to read.
  const fs::path ok = db3_with_view("tables.db3", "");
  EXPECT_EQ(open_input(ok).source->size(), 0u);
}

// A ROS 2 .db3 of one PointCloud2 message whose data is `data`.
fs::path db3_with_message(const std::string& name, const std::string& data) {
  const fs::path p = temp(name);
  fs::remove(p);
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db,
                         "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);"
                         "INSERT INTO topics VALUES (1, '/points', 'sensor_msgs/msg/PointCloud2', 'cdr');"
                         "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES (1, 5, ?)", -1, &st, nullptr), SQLITE_OK);
  sqlite3_bind_blob(st, 1, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
  EXPECT_EQ(sqlite3_step(st), SQLITE_DONE);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return p;
}

// Compressed by message: a message whose zstd frame declares more than the limit is refused before
// it is decoded; one that declares nothing is stopped one byte past the limit.
TEST(Bounds, Ros2MessageCompressedBeyondTheLimitIsRefused) {
  const fs::path bomb = db3_with_message("message_bomb.db3", zstd_zeros(kBomb));
  dsc::test::expect_file_error([&] { open_input(bomb); }, bomb,
                               "(message 0): zstd data declares 1610612736 bytes uncompressed, more than the limit of "
                               "268435456 bytes (InputOptions::max_chunk_bytes, --max-chunk-mib)");
  const fs::path unsized = db3_with_message("message_unsized.db3", zstd_zeros_unsized(kBomb));
  InputOptions o;
  o.max_chunk_bytes = kSmall;
  dsc::test::expect_file_error([&] { open_input(unsized, o); }, unsized,
                               "(message 0): zstd data decompresses to more than the limit of 1179648 bytes");
  // Within the limit, the zeros are decoded: a CDR PointCloud2 of no fields.
  const fs::path zeros = db3_with_message("message_zeros.db3", zstd_zeros_unsized(1000));
  dsc::test::expect_file_error([&] { open_input(zeros, o).source->frame(0); }, zeros,
                               "(message 0): PointCloud2 has no x field (fields: none)");
  const fs::path cut = db3_with_message("message_cut.db3", zstd_zeros(kSmall).substr(0, 40));
  dsc::test::expect_file_error([&] { open_input(cut); }, cut, "(message 0): ");
}

// TMPDIR for one scope (the folder of the decompressed copies of compressed storage files).
class TempDirScope {
 public:
  explicit TempDirScope(const fs::path& dir) : dir_(dir) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    const char* old = std::getenv("TMPDIR");
    if (old) old_ = old;
    had_ = old != nullptr;
    ::setenv("TMPDIR", dir.c_str(), 1);
  }
  ~TempDirScope() {
    if (had_) ::setenv("TMPDIR", old_.c_str(), 1);
    else ::unsetenv("TMPDIR");
  }
  bool empty() const { return fs::is_empty(dir_); }

 private:
  fs::path dir_;
  std::string old_;
  bool had_ = false;
};

// Compressed by file: the decompressed copy is bounded (by InputOptions::max_file_bytes: a frame
// declaring more is refused before anything is written, one declaring nothing is stopped at the
// limit) and never left behind, whether the bag opens or not.
TEST(Bounds, Ros2StorageFileCompressedBeyondTheLimitIsRefusedAndLeavesNothing) {
  const fs::path bomb = temp("bomb.db3.zstd"), unsized = temp("unsized.db3.zstd"), zeros = temp("zeros.db3.zstd"),
                 cut = temp("cut.db3.zstd");
  const TempDirScope tmp(temp("tmpdir"));  // (after temp(): testing::TempDir() follows TMPDIR)
  InputOptions o;
  o.max_file_bytes = std::uint64_t{1} << 20;
  std::ofstream(bomb, std::ios::binary) << zstd_zeros(kBomb);
  EXPECT_EQ(dsc::sources::detect_format(bomb), "ros2");
  dsc::test::expect_file_error([&] { open_input(bomb, o); }, bomb,
                               "the compressed storage file declares 1610612736 bytes uncompressed, more than the limit "
                               "of 1048576 bytes (InputOptions::max_file_bytes, --max-file-mib)");
  EXPECT_TRUE(tmp.empty());
  std::ofstream(unsized, std::ios::binary) << zstd_zeros_unsized(kBomb);
  dsc::test::expect_file_error([&] { open_input(unsized, o); }, unsized,
                               "the compressed storage file decompresses to more than the limit of 1048576 bytes");
  EXPECT_TRUE(tmp.empty());
  // Zeros within the limit decompress, and are no sqlite3 database.
  std::ofstream(zeros, std::ios::binary) << zstd_zeros_unsized(4096);
  dsc::test::expect_file_error([&] { open_input(zeros, o); }, zeros, "zeros.db3.zstd");
  EXPECT_TRUE(tmp.empty());
  if (!fs::exists(kFx / "ros2_zstd_file")) GTEST_SKIP() << "no fixtures in " << kFx;
  // A storage file cut short is refused naming it.
  const fs::path part = kFx / "ros2_zstd_file" / "ros2_zstd_file_0.db3.zstd";
  const std::string whole = slurp(part);
  std::ofstream(cut, std::ios::binary) << whole.substr(0, whole.size() / 2);
  dsc::test::expect_file_error([&] { open_input(cut); }, cut, "zstd data ends early");
  EXPECT_TRUE(tmp.empty());
  // A bag that opens keeps no file in TMPDIR either (its copies are unlinked once open), and reads.
  for (const char* bag : {"ros2_zstd_file", "mcap_zstd_file"}) {
    const auto s = open_input(kFx / bag);
    EXPECT_TRUE(tmp.empty()) << bag;
    EXPECT_GT(s.source->frame(s.source->size() - 1).size(), 0u) << bag;
  }
  EXPECT_TRUE(tmp.empty());
}

}  // namespace
