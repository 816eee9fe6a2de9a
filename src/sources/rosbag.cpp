// ROS 1 bags, format 2.0 (http://wiki.ros.org/Bags/Format/2.0): the index at the end gives the
// connections and chunks; each chunk's index records give the offsets of its messages, so opening
// reads only headers and indexes, and frame(i) decompresses one chunk (raw, bz2 or lz4).
#include <algorithm>
#include <cstring>
#include <map>
#include <set>

#include "bag_file.hpp"
#include "dsc/error.hpp"
#include "dsc/sources/livox.hpp"
#include "dsc/sources/parse.hpp"
#include "recording.hpp"

namespace dsc::sources {

namespace {

template <typename T>
T le(std::string_view v, const std::string& name, const char* what) {
  if (v.size() != sizeof(T))
    throw file_error(name, std::string("bag record field ") + what + " has " + std::to_string(v.size()) + " bytes, not " +
                               std::to_string(sizeof(T)));
  T x;
  std::memcpy(&x, v.data(), sizeof(T));
  return x;
}

std::string_view field(const std::vector<BagField>& h, const char* key) {
  for (const auto& f : h)
    if (f.name == key) return f.value;
  return {};
}

bool has(const std::vector<BagField>& h, const char* key) {
  for (const auto& f : h)
    if (f.name == key) return true;
  return false;
}

template <typename T>
T required(const std::vector<BagField>& h, const char* key, const std::string& name) {
  if (!has(h, key)) throw file_error(name, std::string("bag record without its '") + key + "' field");
  return le<T>(field(h, key), name, key);
}

std::uint8_t op_of(const std::vector<BagField>& h, const std::string& name) { return required<std::uint8_t>(h, "op", name); }

double ros_time(std::uint64_t t) { return static_cast<double>(t & 0xffffffffu) + 1e-9 * static_cast<double>(t >> 32); }

constexpr std::uint32_t kMaxHeader = 64u << 20;

}  // namespace

std::vector<BagField> parse_ros1_header(std::string_view b, const std::string& name) {
  std::vector<BagField> out;
  std::size_t pos = 0;
  while (pos < b.size()) {
    if (b.size() - pos < 4) throw file_error(name, "bag record header: truncated field length");
    std::uint32_t len;
    std::memcpy(&len, b.data() + pos, 4);
    pos += 4;
    if (len > b.size() - pos) throw file_error(name, "bag record header: field of " + std::to_string(len) + " bytes overruns the header");
    const std::string_view f = b.substr(pos, len);
    pos += len;
    const std::size_t eq = f.find('=');
    if (eq == std::string_view::npos) throw file_error(name, "bag record header: field without '='");
    out.push_back({std::string(f.substr(0, eq)), std::string(f.substr(eq + 1))});
  }
  return out;
}

std::vector<BagRecord> parse_ros1_records(std::string_view b, const std::string& name) {
  std::vector<BagRecord> out;
  std::size_t pos = 0;
  auto u32 = [&](const char* what) {
    if (b.size() - pos < 4) throw file_error(name, std::string("truncated bag record: no ") + what);
    std::uint32_t v;
    std::memcpy(&v, b.data() + pos, 4);
    pos += 4;
    return v;
  };
  while (pos < b.size()) {
    BagRecord r;
    r.offset = pos;
    const std::uint32_t hl = u32("header length");
    if (hl > b.size() - pos) throw file_error(name, "truncated bag record: header of " + std::to_string(hl) + " bytes");
    r.header = parse_ros1_header(b.substr(pos, hl), name);
    pos += hl;
    const std::uint32_t dl = u32("data length");
    if (dl > b.size() - pos) throw file_error(name, "truncated bag record: data of " + std::to_string(dl) + " bytes");
    r.data = b.substr(pos, dl);
    pos += dl;
    out.push_back(std::move(r));
  }
  return out;
}

namespace detail {

namespace {

// A record read from the file: its header fields, where its data lies and how long it is.
struct FileRecord {
  std::vector<BagField> header;
  std::uint64_t data_pos = 0;
  std::uint32_t data_len = 0;
  std::uint64_t end = 0;
};

FileRecord read_record(const PositionalFile& f, std::uint64_t pos) {
  FileRecord r;
  std::uint32_t hl;
  std::memcpy(&hl, f.read(pos, 4, "bag record header length").data(), 4);
  if (hl > kMaxHeader) throw file_error(f.path(), "bag record at offset " + std::to_string(pos) + " has a header of " + std::to_string(hl) + " bytes: corrupt");
  r.header = parse_ros1_header(f.read(pos + 4, hl, "bag record header"), f.path());
  std::uint32_t dl;
  std::memcpy(&dl, f.read(pos + 4 + hl, 4, "bag record data length").data(), 4);
  r.data_pos = pos + 8 + hl;
  r.data_len = dl;
  r.end = r.data_pos + dl;
  if (r.end > f.size())
    throw file_error(f.path(), "truncated bag: the record at offset " + std::to_string(pos) + " needs " + std::to_string(r.end) +
                                   " bytes, the file has " + std::to_string(f.size()));
  return r;
}

class RosBag : public Recording {
 public:
  RosBag(const fs::path& path, const InputOptions& options, InputInfo& info)
      : file_(path.string()), max_chunk_(options.max_chunk_bytes),
        cache_([this](std::size_t c) { return load_chunk(c); }, options.max_chunk_bytes) {
    const std::string& topic = options.topic;
    name_ = path.stem().string();
    const std::string& p = file_.path();
    if (file_.size() < 13 || file_.read(0, 13, "magic") != "#ROSBAG V2.0\n") {
      const std::string head = file_.read(0, std::min<std::uint64_t>(13, file_.size()), "magic");
      throw file_error(p, head.rfind("#ROSBAG V", 0) == 0 ? "ROS bag version " + head.substr(9, 3) + " is not supported (2.0 is)"
                                                          : "not a ROS 1 bag (no \"#ROSBAG V2.0\" magic)");
    }
    const FileRecord bh = read_record(file_, 13);
    if (op_of(bh.header, p) != 0x03) throw file_error(p, "bag does not start with a bag header record");
    const auto index_pos = required<std::uint64_t>(bh.header, "index_pos", p);
    const auto conn_count = required<std::uint32_t>(bh.header, "conn_count", p);
    const auto chunk_count = required<std::uint32_t>(bh.header, "chunk_count", p);
    if (index_pos == 0)
      throw file_error(p, "bag has no index (the recording was not closed): `rosbag reindex` rebuilds it");
    if (index_pos >= file_.size())
      throw file_error(p, "truncated bag: its index at offset " + std::to_string(index_pos) + " lies beyond the end of the file (" +
                              std::to_string(file_.size()) + " bytes); `rosbag reindex` rebuilds it");

    // The index section: connections, then chunk infos.
    std::map<std::uint32_t, std::pair<std::string, std::string>> conns;  // id -> topic, type
    struct ChunkInfo {
      std::uint64_t pos;
      std::vector<std::pair<std::uint32_t, std::uint32_t>> counts;
    };
    std::vector<ChunkInfo> infos;
    for (std::uint64_t pos = index_pos; pos < file_.size();) {
      const FileRecord r = read_record(file_, pos);
      const auto op = op_of(r.header, p);
      if (op == 0x07) {
        const auto id = required<std::uint32_t>(r.header, "conn", p);
        const auto ch = parse_ros1_header(file_.read(r.data_pos, r.data_len, "connection header"), p);
        conns[id] = {std::string(field(r.header, "topic")), std::string(field(ch, "type"))};
      } else if (op == 0x06) {
        ChunkInfo ci;
        ci.pos = required<std::uint64_t>(r.header, "chunk_pos", p);
        const auto n = required<std::uint32_t>(r.header, "count", p);
        if (std::uint64_t{n} * 8 != r.data_len) throw file_error(p, "chunk info record: " + std::to_string(n) + " counts in " + std::to_string(r.data_len) + " bytes");
        const std::string d = file_.read(r.data_pos, r.data_len, "chunk info");
        for (std::uint32_t k = 0; k < n; ++k) {
          std::uint32_t c, m;
          std::memcpy(&c, d.data() + 8 * k, 4);
          std::memcpy(&m, d.data() + 8 * k + 4, 4);
          ci.counts.emplace_back(c, m);
        }
        infos.push_back(std::move(ci));
      }
      pos = r.end;
    }
    if (conns.size() != conn_count || infos.size() != chunk_count)
      throw file_error(p, "bag index holds " + std::to_string(conns.size()) + " connections and " + std::to_string(infos.size()) +
                              " chunks, its header says " + std::to_string(conn_count) + " and " + std::to_string(chunk_count));

    // Topics and the one to read.
    std::map<std::string, TopicInfo> topics;
    for (const auto& [id, tt] : conns) {
      auto& t = topics[tt.first];
      t.name = tt.first;
      t.type = tt.second;
    }
    for (const auto& ci : infos)
      for (const auto& [c, m] : ci.counts)
        if (conns.count(c)) topics[conns[c].first].messages += m;
    for (const auto& [n, t] : topics) info.topics.push_back(t);
    info.topic = choose_topic(info.topics, topic, p);
    decoder_.emplace(info, false);
    std::set<std::uint32_t> wanted;
    for (const auto& [id, tt] : conns)
      if (tt.first == info.topic) wanted.insert(id);

    // Each chunk's header and the index records after it.
    for (std::size_t chunk_number = 0; chunk_number < infos.size(); ++chunk_number) {
      const ChunkInfo& ci = infos[chunk_number];
      bool any = false;
      for (const auto& [c, m] : ci.counts) any = any || (wanted.count(c) && m > 0);
      if (!any) continue;
      const FileRecord ch = read_record(file_, ci.pos);
      if (op_of(ch.header, p) != 0x05) throw file_error(p, "chunk info points at offset " + std::to_string(ci.pos) + ", which is no chunk");
      Chunk chunk{{chunk_number, ci.pos, required<std::uint32_t>(ch.header, "size", p), std::string(field(ch.header, "compression"))},
                  ch.data_pos, ch.data_len};
      check_chunk_size(chunk.spec, max_chunk_, p);  // a bomb is refused at opening, before any frame
      const std::size_t chunk_index = chunks_.size();
      chunks_.push_back(chunk);
      std::uint64_t pos = ch.end;
      for (std::size_t k = 0; k < ci.counts.size(); ++k) {
        const FileRecord ix = read_record(file_, pos);
        pos = ix.end;
        if (op_of(ix.header, p) != 0x04) throw file_error(p, "expected the index records of the chunk at offset " + std::to_string(ci.pos));
        const auto conn = required<std::uint32_t>(ix.header, "conn", p);
        const auto count = required<std::uint32_t>(ix.header, "count", p);
        if (!wanted.count(conn)) continue;
        if (std::uint64_t{count} * 12 != ix.data_len) throw file_error(p, "index record: " + std::to_string(count) + " entries in " + std::to_string(ix.data_len) + " bytes");
        const std::string d = file_.read(ix.data_pos, ix.data_len, "index entries");
        for (std::uint32_t e = 0; e < count; ++e) {
          std::uint64_t t;
          std::uint32_t off;
          std::memcpy(&t, d.data() + 12 * e, 8);
          std::memcpy(&off, d.data() + 12 * e + 8, 4);
          if (off >= chunk.spec.size) throw file_error(p, "index entry points beyond its chunk");
          msgs_.push_back({ros_time(t), chunk_index, off, 0});
        }
      }
    }
    std::stable_sort(msgs_.begin(), msgs_.end(), [](const MessageRef& a, const MessageRef& b) { return a.time < b.time; });
    trajectory_.times.reserve(msgs_.size());
    for (const auto& m : msgs_) trajectory_.times.push_back(m.time);
    if (!msgs_.empty()) {
      std::shared_ptr<const std::string> keep;
      info.fields = decoder_->fields(message(0, keep), p);
    }
  }

  std::size_t size() const override { return msgs_.size(); }

  PointCloud frame(std::size_t i) const override {
    std::shared_ptr<const std::string> keep;
    const std::string what = file_.path() + " (message " + std::to_string(i) + ")";
    return decoder_->points(message(i, keep), what);
  }

 private:
  struct Chunk {
    ChunkSpec spec;
    std::uint64_t data_pos;
    std::uint32_t data_len;
  };

  std::string load_chunk(std::size_t c) const {
    const Chunk& ch = chunks_.at(c);
    return decompress(ch.spec, file_.read(ch.data_pos, ch.data_len, "chunk"), max_chunk_, file_.path());
  }

  // The serialised message i (a view into its cached chunk, kept alive by `keep`).
  std::string_view message(std::size_t i, std::shared_ptr<const std::string>& keep) const {
    const MessageRef& m = msgs_.at(i);
    auto chunk = cache_.get(m.chunk);
    const std::string_view rest = std::string_view(*chunk).substr(static_cast<std::size_t>(m.offset));
    const std::string& p = file_.path();
    if (rest.size() < 4) throw file_error(p, "truncated message record in chunk");
    std::uint32_t hl;
    std::memcpy(&hl, rest.data(), 4);
    if (hl > rest.size() - 4) throw file_error(p, "truncated message record in chunk");
    const auto h = parse_ros1_header(rest.substr(4, hl), p);
    if (op_of(h, p) != 0x02) throw file_error(p, "index entry does not point at a message record");
    if (rest.size() - 4 - hl < 4) throw file_error(p, "truncated message record in chunk");
    std::uint32_t dl;
    std::memcpy(&dl, rest.data() + 4 + hl, 4);
    if (dl > rest.size() - 8 - hl) throw file_error(p, "truncated message data in chunk");
    const std::string_view data = rest.substr(8 + hl, dl);
    keep = chunk;
    return data;
  }

  PositionalFile file_;
  std::uint64_t max_chunk_;
  std::vector<Chunk> chunks_;
  std::vector<MessageRef> msgs_;
  std::optional<LidarDecoder> decoder_;
  ChunkCache cache_;
};

}  // namespace

bool is_pointcloud2_type(const std::string& type) {
  return type == "sensor_msgs/PointCloud2" || type == "sensor_msgs/msg/PointCloud2";
}

bool is_lidar_type(const std::string& type) { return is_pointcloud2_type(type) || is_livox_custom_type(type); }

std::string choose_topic(const std::vector<TopicInfo>& topics, const std::string& wanted, const std::string& file) {
  auto list = [&] {
    std::string s;
    for (const auto& t : topics) s += (s.empty() ? "" : ", ") + t.name + " (" + t.type + ", " + std::to_string(t.messages) + ")";
    return s.empty() ? std::string("none") : s;
  };
  if (!wanted.empty()) {
    for (const auto& t : topics)
      if (t.name == wanted) {
        if (!is_lidar_type(t.type))
          throw file_error(file, "topic " + wanted + " is " + t.type + ", not sensor_msgs/PointCloud2 or a Livox CustomMsg");
        return wanted;
      }
    throw file_error(file, "no topic " + wanted + " (topics: " + list() + ")");
  }
  std::vector<std::string> clouds;
  for (const auto& t : topics)
    if (is_lidar_type(t.type)) clouds.push_back(t.name);
  if (clouds.size() == 1) return clouds[0];
  throw file_error(file, std::string(clouds.empty() ? "no LiDAR topic (sensor_msgs/PointCloud2 or Livox CustomMsg)"
                                                    : "several LiDAR topics; pick one with --topic") +
                             " (topics: " + list() + ")");
}

OpenedSource open_rosbag(const fs::path& file, const InputOptions& options) {
  OpenedSource o;
  o.info.kind = "rosbag";
  o.info.path = file;
  auto bag = std::make_shared<RosBag>(file, options, o.info);
  o.info.times = "bag record times";
  const std::string identity = bag_identity({file}, o.info.topic);
  return finish_recording(std::move(bag), std::move(o), options, identity);
}

}  // namespace detail

}  // namespace dsc::sources
