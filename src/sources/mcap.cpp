// MCAP files (https://mcap.dev/spec), ROS 2's default storage: Schema / Channel / Message
// records, top level or in Chunks (uncompressed, lz4 frame or zstd). Written by hand: Debian 12
// packages no MCAP library (docs/io.md). Opening walks the data section once, one chunk in memory
// at a time, and lists the messages of the topic; frame(i) decompresses one chunk (cached).
#include <algorithm>
#include <cstring>
#include <map>
#include <system_error>

#include "bag_file.hpp"
#include "dsc/error.hpp"
#include "dsc/sources/parse.hpp"
#include "recording.hpp"

namespace dsc::sources {

namespace {

constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

class Cursor {
 public:
  Cursor(std::string_view b, const std::string& name, const char* record) : b_(b), name_(name), record_(record) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string_view bytes(std::uint64_t n) {
    need(n);
    const auto v = b_.substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  std::string string() { return std::string(bytes(get<std::uint32_t>())); }
  std::string_view rest() { return bytes(b_.size() - pos_); }
  std::size_t pos() const { return pos_; }

 private:
  void need(std::uint64_t n) const {
    if (b_.size() - pos_ < n) throw file_error(name_, std::string("malformed MCAP ") + record_ + " record (too short)");
  }
  std::string_view b_;
  const std::string& name_;
  const char* record_;
  std::size_t pos_ = 0;
};

// Calls fn(record) for each record of `b` in order, as parse_mcap_records lists them: a chunk of
// millions of tiny records is walked without a list of them.
template <typename Fn>
void each_mcap_record(std::string_view b, const std::string& name, bool stop_at_data_end, Fn&& fn) {
  std::size_t pos = 0;
  while (pos < b.size()) {
    if (b.size() - pos < 9) throw file_error(name, "truncated MCAP: a record header at offset " + std::to_string(pos) + " is cut off");
    McapRecord r;
    r.op = static_cast<std::uint8_t>(b[pos]);
    std::uint64_t len;
    std::memcpy(&len, b.data() + pos + 1, 8);
    if (len > b.size() - pos - 9)
      throw file_error(name, "truncated MCAP: the record at offset " + std::to_string(pos) + " needs " + std::to_string(len) +
                                 " bytes, " + std::to_string(b.size() - pos - 9) + " are left");
    r.content = b.substr(pos + 9, static_cast<std::size_t>(len));
    r.offset = pos;
    pos += 9 + static_cast<std::size_t>(len);
    fn(r);
    if (stop_at_data_end && (r.op == 0x0F || r.op == 0x02)) break;  // DataEnd, Footer
  }
}

}  // namespace

std::vector<McapRecord> parse_mcap_records(std::string_view b, const std::string& name, bool stop_at_data_end) {
  std::vector<McapRecord> out;
  each_mcap_record(b, name, stop_at_data_end, [&](const McapRecord& r) { out.push_back(r); });
  return out;
}

namespace detail {

namespace {

class Mcap : public Recording {
 public:
  Mcap(const std::vector<fs::path>& files, const std::string& name, const InputOptions& options, InputInfo& info)
      : max_chunk_(options.max_chunk_bytes), cache_(load_chunk(), options.max_chunk_bytes) {
    name_ = name;
    const std::string& topic = options.topic;
    std::map<std::string, TopicInfo> topics;
    struct Pending {
      std::size_t file;
      std::uint16_t channel;
      MessageRef ref;
    };
    std::vector<Pending> found;
    std::vector<std::map<std::uint16_t, std::string>> channel_topic(files.size());
    std::vector<std::map<std::uint16_t, bool>> channel_cloud(files.size());  // only clouds' messages are listed
    std::size_t chunk_number = 0;  // in each file
    for (std::size_t k = 0; k < files.size(); ++k, chunk_number = 0) {
      if (files[k].extension() == ".zstd") {  // a ROS 2 bag compressed by file: read from its decompressed copy
        with_decompressed_copy(files[k], options.max_file_bytes, [&](const std::string& copy) {
          files_.push_back(std::make_unique<PositionalFile>(copy, files[k].string()));
        });
      } else {
        files_.push_back(std::make_unique<PositionalFile>(files[k].string()));
      }
      const PositionalFile& f = *files_.back();
      const std::string& p = f.path();
      if (f.size() < 8 || f.read(0, 8, "magic") != std::string(kMagic, 8)) throw file_error(p, "not an MCAP file (no MCAP magic)");
      std::map<std::uint16_t, std::pair<std::string, std::string>> schemas;  // id -> name, encoding
      std::map<std::uint16_t, std::uint16_t> channel_schema;
      // Walks the records of a byte range: one top-level record (chunk = kNoChunk, at file offset
      // base) or a decompressed chunk.
      auto walk = [&](std::string_view bytes, std::size_t chunk, std::uint64_t base) {
        each_mcap_record(bytes, p, chunk == kNoChunk, [&](const McapRecord& r) {
          if (r.op == 0x03) {  // Schema
            Cursor c(r.content, p, "Schema");
            const auto id = c.get<std::uint16_t>();
            const std::string sname = c.string(), enc = c.string();
            schemas[id] = {sname, enc};
          } else if (r.op == 0x04) {  // Channel
            Cursor c(r.content, p, "Channel");
            const auto id = c.get<std::uint16_t>();
            channel_schema[id] = c.get<std::uint16_t>();
            const std::string t = c.string(), enc = c.string();
            channel_topic[k][id] = t;
            auto& ti = topics[t];
            ti.name = t;
            const auto s = schemas.find(channel_schema[id]);
            ti.type = s != schemas.end() ? s->second.first : "?";
            channel_cloud[k][id] = is_lidar_type(ti.type);
            if (enc != "cdr") encodings_[t] = enc;
          } else if (r.op == 0x05) {  // Message
            Cursor c(r.content, p, "Message");
            const auto ch = c.get<std::uint16_t>();
            c.get<std::uint32_t>();
            const auto log_time = c.get<std::uint64_t>();
            c.get<std::uint64_t>();
            const auto it = channel_topic[k].find(ch);
            if (it == channel_topic[k].end()) throw file_error(p, "MCAP message on channel " + std::to_string(ch) + " before its Channel record");
            topics[it->second].messages++;
            if (!channel_cloud[k][ch]) return;  // only a LiDAR topic can be read
            const std::uint64_t data_off = base + r.offset + 9 + c.pos();
            found.push_back({k, ch, {static_cast<double>(log_time / 1000000000) + 1e-9 * static_cast<double>(log_time % 1000000000),
                                     chunk, data_off, r.content.size() - c.pos()}});
          }
        });
      };
      // The data section is read in pieces: record headers from the file, chunk contents as
      // they come, so the file is never in memory whole.
      std::uint64_t pos = 8;
      bool ended = false;  // DataEnd or Footer seen: a complete file
      while (pos < f.size()) {
        if (f.size() - pos < 9) throw file_error(p, "truncated MCAP: a record header at offset " + std::to_string(pos) + " is cut off");
        const std::string head = f.read(pos, 9, "record header");
        const auto op = static_cast<std::uint8_t>(head[0]);
        std::uint64_t len;
        std::memcpy(&len, head.data() + 1, 8);
        if (len > f.size() - pos - 9)
          throw file_error(p, "truncated MCAP: the record at offset " + std::to_string(pos) + " needs " + std::to_string(len) +
                                  " bytes, the file has " + std::to_string(f.size() - pos - 9) + " after its header");
        if (op == 0x0F || op == 0x02) {  // DataEnd / Footer: the summary follows
          ended = true;
          break;
        }
        if (op == 0x03 || op == 0x04 || op == 0x05 || op == 0x06) {
          const std::uint64_t keep = op == 0x06 ? std::min<std::uint64_t>(len, 1u << 16) : len;  // a chunk: its header only
          std::string rec = head + f.read(pos + 9, keep, "record");
          if (op == 0x06) {
            Cursor c(std::string_view(rec).substr(9), p, "Chunk");
            c.get<std::uint64_t>();
            c.get<std::uint64_t>();
            const auto size = c.get<std::uint64_t>();
            c.get<std::uint32_t>();
            std::string codec = c.string();
            const auto dlen = c.get<std::uint64_t>();
            const std::uint64_t data_pos = pos + 9 + c.pos();
            if (dlen > f.size() - data_pos) throw file_error(p, "truncated MCAP: a chunk overruns the file");
            if (codec.empty()) codec = "none";
            chunks_.push_back({{chunk_number++, pos, size, codec}, k, data_pos, dlen});
            const std::string data = decompress(chunks_.back().spec, f.read(data_pos, dlen, "chunk"), max_chunk_, p);
            walk(data, chunks_.size() - 1, 0);
          } else {
            walk(rec, kNoChunk, pos);
          }
        }
        pos += 9 + len;
      }
      if (!ended) throw file_error(p, "truncated MCAP: the file ends after " + std::to_string(pos) + " bytes without its DataEnd / Footer record");
    }
    for (const auto& [n, t] : topics) info.topics.push_back(t);
    info.topic = choose_topic(info.topics, topic, files.front().string());
    if (encodings_.count(info.topic))
      throw file_error(files.front().string(), "topic " + info.topic + " is encoded as '" + encodings_[info.topic] + "', not cdr");
    for (const auto& m : found)
      if (channel_topic[m.file][m.channel] == info.topic) {
        msgs_.push_back(m.ref);
        file_of_.push_back(m.file);
      }
    std::vector<std::size_t> order(msgs_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return msgs_[a].time < msgs_[b].time; });
    std::vector<MessageRef> sorted;
    std::vector<std::size_t> files_sorted;
    for (auto i : order) {
      sorted.push_back(msgs_[i]);
      files_sorted.push_back(file_of_[i]);
      trajectory_.times.push_back(msgs_[i].time);
    }
    msgs_ = std::move(sorted);
    file_of_ = std::move(files_sorted);
    decoder_.emplace(info, true);
    if (!msgs_.empty()) info.fields = decoder_->fields(message(0), files.front().string());
  }

  std::size_t size() const override { return msgs_.size(); }

  PointCloud frame(std::size_t i) const override {
    const std::string bytes = message(i);
    const std::string what = files_[file_of_.at(i)]->path() + " (message " + std::to_string(i) + ")";
    return decoder_->points(bytes, what);
  }

 private:
  static constexpr std::size_t kNoChunk = ~std::size_t{0};
  struct Chunk {
    ChunkSpec spec;
    std::size_t file;
    std::uint64_t data_pos, data_len;
  };

  ChunkCache::Loader load_chunk() const {
    return [this](std::size_t c) {
      const Chunk& ch = chunks_.at(c);
      const PositionalFile& f = *files_[ch.file];
      return decompress(ch.spec, f.read(ch.data_pos, ch.data_len, "chunk"), max_chunk_, f.path());
    };
  }

  std::string message(std::size_t i) const {
    const MessageRef& m = msgs_.at(i);
    const PositionalFile& f = *files_[file_of_[i]];
    std::string bytes;
    if (m.chunk == kNoChunk) {
      bytes = f.read(m.offset, m.size, "message");
    } else {
      const auto data = cache_.get(m.chunk);
      if (m.offset > data->size() || data->size() - m.offset < m.size) throw file_error(f.path(), "MCAP message beyond its chunk");
      bytes = data->substr(static_cast<std::size_t>(m.offset), static_cast<std::size_t>(m.size));
    }
    // A ROS 2 bag compressed by message: the record holds zstd frames of the CDR bytes.
    if (is_zstd_frame(bytes)) return zstd_decompress_message(bytes, max_chunk_, f.path() + " (message " + std::to_string(i) + ")");
    return bytes;
  }

  std::uint64_t max_chunk_;
  std::vector<std::unique_ptr<PositionalFile>> files_;
  std::vector<Chunk> chunks_;
  std::vector<MessageRef> msgs_;
  std::vector<std::size_t> file_of_;
  std::map<std::string, std::string> encodings_;
  std::optional<LidarDecoder> decoder_;
  ChunkCache cache_;
};

}  // namespace

OpenedSource open_mcap(const fs::path& path, const InputOptions& options) {
  return open_ros2_bag<Mcap>(path, options, "mcap", ros2_compressed_by_file(path) ? ".zstd" : ".mcap", "MCAP log times");
}

}  // namespace detail

}  // namespace dsc::sources
