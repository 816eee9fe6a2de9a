// MCAP files (https://mcap.dev/spec), ROS 2's default storage: Schema / Channel / Message
// records, top level or in Chunks (uncompressed, lz4 frame or zstd). Written by hand: Debian 12
// packages no MCAP library (docs/io.md). Opening walks the data section once, one chunk in memory
// at a time, and lists the messages of the topic; frame(i) decompresses one chunk (cached).
#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <string_view>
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
    std::vector<std::uint16_t> found_channel;  // of each msgs_ entry, until the topic is chosen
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
            msgs_.push_back({static_cast<double>(log_time / 1000000000) + 1e-9 * static_cast<double>(log_time % 1000000000),
                             base + r.offset, static_cast<std::uint32_t>(chunk), static_cast<std::uint32_t>(k)});
            found_channel.push_back(ch);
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
    // Only the chosen topic's messages, in time order (stable); the list is the memory that grows
    // with the number of messages (a chunk can hold millions of tiny ones), so it is filtered in
    // place and sorted only where out of order.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < msgs_.size(); ++i)
      if (channel_topic[msgs_[i].file][found_channel[i]] == info.topic) msgs_[kept++] = msgs_[i];
    msgs_.resize(kept);
    std::vector<std::uint16_t>().swap(found_channel);
    auto by_time = [](const Ref& a, const Ref& b) { return a.time < b.time; };
    if (!std::is_sorted(msgs_.begin(), msgs_.end(), by_time)) std::stable_sort(msgs_.begin(), msgs_.end(), by_time);
    trajectory_.times.reserve(msgs_.size());
    for (const auto& m : msgs_) trajectory_.times.push_back(m.time);
    decoder_.emplace(info, true);
    if (!msgs_.empty()) {
      std::shared_ptr<const std::string> keep;
      std::string owned;
      info.fields = decoder_->fields(message(0, keep, owned), files.front().string());
    }
  }

  std::size_t size() const override { return msgs_.size(); }

  PointCloud frame(std::size_t i) const override {
    std::shared_ptr<const std::string> keep;
    std::string owned;
    const std::string_view bytes = message(i, keep, owned);
    const std::string what = files_[msgs_.at(i).file]->path() + " (message " + std::to_string(i) + ")";
    return decoder_->points(bytes, what);
  }

 private:
  static constexpr std::size_t kNoChunk = ~std::size_t{0};
  // A listed message: 24 bytes (a chunk of 256 MiB holds up to 8.7 million 31-byte Message
  // records). `offset`: of its Message record, in its chunk or (chunk == kNoChunk32) the file.
  static constexpr std::uint32_t kNoChunk32 = ~std::uint32_t{0};
  struct Ref {
    double time;
    std::uint64_t offset;
    std::uint32_t chunk, file;
  };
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

  // The serialised message i: a view into its cached chunk (kept alive by `keep`; a message is
  // never copied out of its chunk) or into `owned` (read from the file, or decompressed).
  std::string_view message(std::size_t i, std::shared_ptr<const std::string>& keep, std::string& owned) const {
    const Ref& m = msgs_.at(i);
    const PositionalFile& f = *files_[m.file];
    // The record (checked when listed): op, u64 length, then channel, sequence, log and publish
    // times (22 bytes), then the data.
    constexpr std::uint64_t kHead = 9 + 22;
    std::string_view bytes;
    std::uint64_t len = 0;
    if (m.chunk == kNoChunk32) {
      std::memcpy(&len, f.read(m.offset + 1, 8, "message").data(), 8);
      if (len < 22) throw file_error(f.path(), "MCAP message record too short");
      owned = f.read(m.offset + kHead, len - 22, "message");
      bytes = owned;
    } else {
      keep = cache_.get(m.chunk);
      const std::string& data = *keep;
      if (m.offset > data.size() || data.size() - m.offset < kHead) throw file_error(f.path(), "MCAP message beyond its chunk");
      std::memcpy(&len, data.data() + m.offset + 1, 8);
      if (len < 22 || data.size() - m.offset - 9 < len) throw file_error(f.path(), "MCAP message beyond its chunk");
      bytes = std::string_view(data).substr(static_cast<std::size_t>(m.offset + kHead), static_cast<std::size_t>(len - 22));
    }
    // A ROS 2 bag compressed by message: the record holds zstd frames of the CDR bytes.
    if (bytes.size() >= 4 && is_zstd_frame(std::string(bytes.substr(0, 4)))) {
      owned = zstd_decompress_message(std::string(bytes), max_chunk_, f.path() + " (message " + std::to_string(i) + ")");
      keep.reset();
      bytes = owned;
    }
    return bytes;
  }

  std::uint64_t max_chunk_;
  std::vector<std::unique_ptr<PositionalFile>> files_;
  std::vector<Chunk> chunks_;
  std::vector<Ref> msgs_;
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
