// ROS 2 .db3 bags compressed by message with a large message declared honestly (fuzz_large.hpp):
// 1 to 3 rows of the same zstd frame, holding filler, one CDR PointCloud2 of the declared size,
// or a small one then filler.
#include <sqlite3.h>

#include "fuzz_large.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc::fuzz::large;
  Params in(data, size);
  Plan plan;
  const std::uint8_t mode = in.byte();
  plan.kind = static_cast<Kind>(mode % 3);
  plan.sized = (mode >> 2) % 4 != 0;
  const int rows = 1 + (mode >> 4) % 3;
  plan.level = mode >> 6;
  plan.limit = read_limit(in);
  const std::uint64_t n = in.size(33);
  Content c;
  c.unit = read_unit(in);
  if (plan.kind == Kind::Filler) {
    c.filler = n;
  } else {
    const std::uint64_t data_len = plan.kind == Kind::Cloud ? n : n % 4096;
    cloud_parts(cloud_layout(in, data_len), data_len, true, c);
    if (plan.kind == Kind::SmallCloudThenFiller) {
      c.prefix += repeat(c.unit, data_len) + c.suffix;
      c.suffix.clear();
      c.filler = n;
    }
  }
  // The frame is the only size statement: it states the real size, or (unsized) none. Above the
  // limit, a stated size is refused by the header alone (the frame holds a few zeros); an unsized
  // stream is cut a little past the limit, where the reader stops.
  plan.want = plan.declared = c.size();
  plan.capped = std::min(plan.want, plan.limit + (std::uint64_t{1} << 20));
  std::string z;
  if (plan.sized && plan.want > plan.limit) {
    z = zstd_declaring(plan.want);
    plan.capped = 4096;
  } else {
    cut(c, plan.capped);
    z = compress(Codec::Zstd, c, plan.sized, plan.level);
  }

  const auto path = dsc::fuzz::scratch("large.db3");
  for (const char* side : {"-journal", "-wal", "-shm"}) dsc::fuzz::scratch(std::string("large.db3") + side);
  std::filesystem::remove(path);
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) dsc::fuzz::finding("harness: cannot create " + path.string());
  sqlite3_exec(db,
               "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;"
               "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);"
               "INSERT INTO topics VALUES (1, '/points', 'sensor_msgs/msg/PointCloud2', 'cdr');"
               "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);",
               nullptr, nullptr, nullptr);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES (1, ?, ?)", -1, &st, nullptr);
  for (int r = 0; r < rows; ++r) {
    sqlite3_bind_int64(st, 1, 1000 + r);
    sqlite3_bind_blob(st, 2, z.data(), static_cast<int>(z.size()), SQLITE_STATIC);
    if (sqlite3_step(st) != SQLITE_DONE) dsc::fuzz::finding(std::string("harness: insert: ") + sqlite3_errmsg(db));
    sqlite3_reset(st);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  read_large(path, "ros2", plan);
  return 0;
}
