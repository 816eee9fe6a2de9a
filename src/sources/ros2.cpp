// ROS 2 bags in sqlite3 storage (.db3): topics(id, name, type, serialization_format) and
// messages(id, topic_id, timestamp, data) with CDR-serialised sensor_msgs/msg/PointCloud2.
// Opening lists the message ids of the topic; frame(i) selects one row. Bags compressed with zstd
// (metadata.yaml's compression_format: zstd): by file (compression_mode FILE: each storage file is
// NAME.db3.zstd, decompressed to a temporary file that is unlinked as soon as sqlite has it open)
// or by message (MESSAGE: each row's data is a zstd frame of the CDR bytes).
#include <sqlite3.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <system_error>

#include "bag_file.hpp"
#include "dsc/error.hpp"
#include "dsc/files.hpp"
#include "dsc/sources/parse.hpp"
#include "recording.hpp"

namespace dsc::sources::detail {

namespace {

std::string text(sqlite3_stmt* st, int col) {
  const unsigned char* t = sqlite3_column_text(st, col);
  return t ? reinterpret_cast<const char*>(t) : "";
}

class Db3 {
 public:
  // `shown`: the name errors give (the compressed file a temporary was decompressed from).
  explicit Db3(const fs::path& path, const std::string& shown = {}) : path_(shown.empty() ? path.string() : shown) {
    std::uint64_t size = 0;
    ::close(open_regular_file(path, &size));  // a FIFO or device named *.db3 is refused, not waited on
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_FULLMUTEX, nullptr) != SQLITE_OK) {
      const std::string e = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw file_error(path_, "not an sqlite3 database: " + e);
    }
    // Every statement is bounded in time: the handler runs every kProgressSteps VM instructions
    // and interrupts a statement past its deadline (query() fails naming the file).
    sqlite3_progress_handler(db_, kProgressSteps, &Db3::past_deadline, this);
    try {
      for (const char* table : {"topics", "messages"}) require_table(table);
    } catch (...) {
      sqlite3_close(db_);  // a constructor that throws runs no destructor
      db_ = nullptr;
      throw;
    }
  }
  ~Db3() { sqlite3_close(db_); }
  Db3(const Db3&) = delete;
  Db3& operator=(const Db3&) = delete;

  // Runs `sql` (with an optional integer or text parameter), calling row(stmt) per result row.
  template <typename Row>
  void query(const char* sql, Row&& row, const sqlite3_int64* param = nullptr, const char* text_param = nullptr) const {
    deadline_ = std::chrono::steady_clock::now() + kQueryLimit;
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(db_, sql, -1, &raw, nullptr) != SQLITE_OK) {
      sqlite3_finalize(raw);
      fail("cannot query");
    }
    const std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> st(raw, sqlite3_finalize);  // also when row() throws
    if (param) sqlite3_bind_int64(st.get(), 1, *param);
    if (text_param) sqlite3_bind_text(st.get(), 1, text_param, -1, SQLITE_STATIC);
    int rc;
    while ((rc = sqlite3_step(st.get())) == SQLITE_ROW) row(st.get());
    if (rc == SQLITE_INTERRUPT)
      fail("a query ran longer than " + std::to_string(kQueryLimit.count()) + " s and was stopped");
    if (rc != SQLITE_DONE) fail("cannot read");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw file_error(path_, what + " (" + sqlite3_errmsg(db_) + "; is this a complete ROS 2 .db3 bag?)");
  }
  const std::string& path() const { return path_; }
  std::mutex& mutex() const { return mutex_; }

 private:
  static constexpr int kProgressSteps = 100000;
  static constexpr std::chrono::seconds kQueryLimit{120};

  static int past_deadline(void* self) {
    return std::chrono::steady_clock::now() > static_cast<const Db3*>(self)->deadline_ ? 1 : 0;
  }

  // `name` must be a table: a view (a recursive one never ends) or a missing table is refused.
  void require_table(const char* name) const {
    std::string type;
    query("SELECT type FROM sqlite_master WHERE name = ? COLLATE NOCASE AND type IN ('table', 'view')", [&](sqlite3_stmt* st) { type = text(st, 0); }, nullptr,
          name);
    if (type.empty()) throw file_error(path_, std::string("no '") + name + "' table (is this a ROS 2 .db3 bag?)");
    if (type != "table")
      throw file_error(path_, std::string("'") + name + "' is a " + type + ", not a table (a ROS 2 .db3 bag stores its " + name +
                                  " in a table)");
  }
  std::string path_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
  mutable std::chrono::steady_clock::time_point deadline_{};
};

class Ros2Bag : public Recording {
 public:
  Ros2Bag(const std::vector<fs::path>& files, const std::string& name, const InputOptions& options, InputInfo& info)
      : max_message_(options.max_chunk_bytes) {
    name_ = name;
    const std::string& topic = options.topic;
    std::map<std::string, TopicInfo> topics;
    for (const auto& f : files) {
      if (f.extension() != ".zstd") {
        dbs_.push_back(std::make_unique<Db3>(f));
        continue;
      }
      // Compressed by file: sqlite opens (and checks) the decompressed copy before it is unlinked.
      with_decompressed_copy(f, options.max_file_bytes, [&](const std::string& copy) { dbs_.push_back(std::make_unique<Db3>(copy, f.string())); });
    }
    std::vector<std::map<std::string, sqlite3_int64>> ids(dbs_.size());  // per file: topic -> id
    for (std::size_t k = 0; k < dbs_.size(); ++k) {
      std::map<sqlite3_int64, std::string> names;
      dbs_[k]->query("SELECT id, name, type, serialization_format FROM topics", [&](sqlite3_stmt* st) {
        const std::string n = text(st, 1);
        auto& t = topics[n];
        t.name = n;
        t.type = text(st, 2);
        ids[k][n] = sqlite3_column_int64(st, 0);
        names[sqlite3_column_int64(st, 0)] = n;
        if (text(st, 3) != "cdr") formats_[n] = text(st, 3);
      });
      dbs_[k]->query("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id", [&](sqlite3_stmt* st) {
        const auto it = names.find(sqlite3_column_int64(st, 0));
        if (it != names.end()) topics[it->second].messages += static_cast<std::size_t>(sqlite3_column_int64(st, 1));
      });
    }
    for (const auto& [n, t] : topics) info.topics.push_back(t);
    info.topic = choose_topic(info.topics, topic, files.front().string());
    decoder_.emplace(info, true);
    if (formats_.count(info.topic))
      throw file_error(files.front().string(), "topic " + info.topic + " is serialised as '" + formats_[info.topic] + "', not cdr");
    // Every file's messages of the topic, in time order across the files (as the other readers:
    // splits of one recording may overlap). A timestamp that is not an integer (a damaged row)
    // is an error, not a time of 0.
    std::vector<std::pair<sqlite3_int64, Row>> stamped;
    for (std::size_t k = 0; k < dbs_.size(); ++k) {
      const auto it = ids[k].find(info.topic);
      if (it == ids[k].end()) continue;
      dbs_[k]->query(
          "SELECT id, timestamp FROM messages WHERE topic_id = ? ORDER BY timestamp, id",
          [&](sqlite3_stmt* st) {
            if (sqlite3_column_type(st, 1) != SQLITE_INTEGER)
              throw file_error(dbs_[k]->path(), "message row " + std::to_string(sqlite3_column_int64(st, 0)) +
                                                    " has a timestamp that is not an integer (a damaged .db3?)");
            stamped.push_back({sqlite3_column_int64(st, 1), Row{k, sqlite3_column_int64(st, 0)}});
          },
          &it->second);
    }
    std::stable_sort(stamped.begin(), stamped.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [ns, row] : stamped) {
      rows_.push_back(row);
      trajectory_.times.push_back(static_cast<double>(ns / 1000000000) + 1e-9 * static_cast<double>(ns % 1000000000));
    }
    if (!rows_.empty()) {
      const std::string bytes = message(0);
      info.fields = decoder_->fields(bytes, dbs_[rows_[0].file]->path() + " (message 0)");
    }
  }

  std::size_t size() const override { return rows_.size(); }

  PointCloud frame(std::size_t i) const override {
    const std::string bytes = message(i);
    const std::string what = dbs_[rows_.at(i).file]->path() + " (message " + std::to_string(i) + ")";
    return decoder_->points(bytes, what);
  }

 private:
  struct Row {
    std::size_t file;
    sqlite3_int64 id;
  };

  std::string message(std::size_t i) const {
    const Row& r = rows_.at(i);
    const Db3& db = *dbs_[r.file];
    std::lock_guard<std::mutex> lock(db.mutex());
    std::string out;
    bool found = false;
    db.query(
        "SELECT data FROM messages WHERE id = ?",
        [&](sqlite3_stmt* st) {
          const void* b = sqlite3_column_blob(st, 0);
          out.assign(static_cast<const char*>(b), static_cast<std::size_t>(sqlite3_column_bytes(st, 0)));
          found = true;
        },
        &r.id);
    if (!found) db.fail("message row " + std::to_string(r.id) + " vanished");
    // Compressed by message: the row holds zstd frames of the CDR bytes, one message's worth.
    if (is_zstd_frame(out))
      return zstd_decompress_message(out, max_message_, db.path() + " (message " + std::to_string(i) + ")");
    return out;
  }

  std::uint64_t max_message_;
  std::vector<std::unique_ptr<Db3>> dbs_;
  std::vector<Row> rows_;
  std::map<std::string, std::string> formats_;
  std::optional<LidarDecoder> decoder_;
};

std::vector<fs::path> bag_files(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ext) {
      refuse_special_file(e.path());
      if (e.is_regular_file(ec)) out.push_back(e.path());
    }
  std::sort(out.begin(), out.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
  if (out.empty()) throw file_error(dir.string(), "no " + ext + " files in this ROS 2 bag folder");
  return out;
}

}  // namespace

std::vector<fs::path> ros2_bag_files(const fs::path& path, const std::string& ext) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return bag_files(path, ext);
  return {path};
}

OpenedSource open_ros2(const fs::path& path, const InputOptions& options) {
  // Compressed by file: the folder's *.db3.zstd (or one such file); by message: plain .db3 files
  // whose rows are zstd frames (recognised by their magic number).
  return open_ros2_bag<Ros2Bag>(path, options, "ros2", ros2_compressed_by_file(path) ? ".zstd" : ".db3",
                                "bag receive timestamps");
}

}  // namespace dsc::sources::detail
