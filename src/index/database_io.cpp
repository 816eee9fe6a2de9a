// Database files: versioned, checksummed, written atomically. Layout (little-endian):
//
//   offset  size  field
//   0       8     magic "DSCDB\r\n\x1a" (the CR LF and ^Z catch text-mode mangling, as PNG's)
//   8       4     u32 version (2; 1 is read too: no origin block)
//   12      4     u32 dim
//   16      8     u64 count
//   24      8     u64 file size in bytes (truncation is named as such)
//   32      ...   version 2: the origin (MapOrigin), two strings of printable ASCII, each a u16
//                 length (<= 1024) then its bytes: method, made_from (method empty: unknown)
//   ...     ...   count entries:
//                   i64 frame, f64 time, u8 flags (bit 0: pose present),
//                   [12 f64: rows 0..2 of the 4x4 pose, row-major, if bit 0],
//                   u32 payload length L, dim f32 key, L f32 payload
//   size-4  4     u32 CRC-32 of every preceding byte
#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "dsc/atomic_file.hpp"
#include "dsc/database.hpp"
#include "dsc/error.hpp"

namespace dsc {

namespace {

constexpr char kMagic[8] = {'D', 'S', 'C', 'D', 'B', '\r', '\n', '\x1a'};
constexpr std::uint32_t kVersion = 2;
constexpr std::uint32_t kVersionWithoutOrigin = 1;
constexpr std::size_t kHeaderBytes = 32;
constexpr std::size_t kMaxOriginField = 1024;
// Bounds that no real map reaches (keys are 20..256 floats, ids count frames, times are seconds
// of a drive or since 1970): a file beyond them is corrupt or crafted.
constexpr std::uint32_t kMaxDim = 65536;
constexpr std::int64_t kMaxFrameId = std::int64_t{1} << 62;
constexpr double kMaxTime = 1e11;

static_assert(sizeof(float) == 4 && sizeof(double) == 8, "the file format assumes IEEE floats");

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

bool little_endian() {
  const std::uint32_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Buffered writer that keeps a running CRC of everything written.
class CrcWriter {
 public:
  explicit CrcWriter(AtomicFile& f) : file_(f) { buf_.reserve(kBuf); }
  template <class T>
  void put(const T& v) { bytes(&v, sizeof v); }
  void bytes(const void* p, std::size_t n) {
    crc_ = crc32(p, n, crc_);
    const char* c = static_cast<const char*>(p);
    buf_.insert(buf_.end(), c, c + n);
    if (buf_.size() >= kBuf) flush();
  }
  void flush() {
    file_.write(buf_.data(), buf_.size());
    buf_.clear();
  }
  std::uint32_t crc() const { return crc_; }

 private:
  static constexpr std::size_t kBuf = 1 << 20;
  AtomicFile& file_;
  std::vector<char> buf_;
  std::uint32_t crc_ = 0;
};

class Reader {
 public:
  Reader(const std::string& data, std::size_t end, std::string path)
      : data_(data), end_(end), path_(std::move(path)) {}
  template <class T>
  T get(const char* what) {
    T v;
    need(sizeof v, what);
    std::memcpy(&v, data_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  void floats(float* out, std::size_t n, const char* what) {
    if (n == 0) return;  // (an empty vector's data() may be null: no memcpy from it)
    if (n > (end_ - pos_) / sizeof(float)) throw file_error(path_, std::string("corrupt: ") + what + " runs past the end");
    std::memcpy(out, data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
  }
  // A u16-length string of printable ASCII (an origin field).
  std::string text(const char* what) {
    const auto n = get<std::uint16_t>(what);
    if (n > kMaxOriginField) {
      throw file_error(path_, std::string("corrupt: ") + what + " of " + std::to_string(n) + " bytes (at most " +
                                  std::to_string(kMaxOriginField) + ")");
    }
    need(n, what);
    std::string s(data_.data() + pos_, n);
    for (const char c : s)
      if (c < 0x20 || c > 0x7e) throw file_error(path_, std::string("corrupt: ") + what + " is not printable text");
    pos_ += n;
    return s;
  }
  std::size_t pos() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }

 private:
  void need(std::size_t n, const char* what) const {
    if (n > end_ - pos_) throw file_error(path_, std::string("corrupt: ") + what + " runs past the end");
  }
  const std::string& data_;
  std::size_t end_;
  std::size_t pos_ = 0;
  std::string path_;
};

void check_origin_field(const std::string& s, const char* what) {
  if (s.size() > kMaxOriginField)
    throw Error(std::string("database: the origin's ") + what + " is longer than " + std::to_string(kMaxOriginField) +
                    " bytes",
                Error::Kind::BadInput);
  for (const char c : s)
    if (c < 0x20 || c > 0x7e)
      throw Error(std::string("database: the origin's ") + what + " is not printable ASCII", Error::Kind::BadInput);
}

}  // namespace

std::string MapOrigin::text() const {
  if (!known()) return "unknown";
  std::string t = "method " + method;
  if (made_from.rfind("model ", 0) == 0) return t + ", " + made_from;
  return t + (made_from.empty() ? "" : " (" + made_from + ")");
}

std::string check_map_origin(const MapOrigin& map, const MapOrigin& run, const std::string& map_path) {
  if (!map.known()) {
    return map_path + ": the map records no method (a file of database format version 1, or saved without an " +
           "origin): it cannot be checked to be of " + run.text() + "; continuing it as such";
  }
  if (map != run) {
    throw file_error(map_path, "the map was made by " + map.text() + ", this run describes with " + run.text() +
                                   ": their descriptors are not comparable (continue a map with the method and "
                                   "model that made it)");
  }
  return {};
}

std::uint32_t crc32(const void* data, std::size_t bytes, std::uint32_t crc) noexcept {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < bytes; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

void Database::save(const std::filesystem::path& path) const { save(path, origin()); }

void Database::save(const std::filesystem::path& path, const MapOrigin& origin) const {
  check_origin_field(origin.method, "method");
  check_origin_field(origin.made_from, "made_from");
  if (!little_endian()) throw Error("database files are little-endian; this host is not", Error::Kind::Internal);
  const std::size_t n = size();
  const std::size_t d = dim();
  std::uint64_t total = kHeaderBytes + 2 + origin.method.size() + 2 + origin.made_from.size() + 4;
  for (std::size_t i = 0; i < n; ++i) {
    total += 8 + 8 + 1 + 4 + 4 * d + 4 * payload(i).size();
    if (entry(i).pose) total += 12 * 8;
  }
  AtomicFile file(path);
  CrcWriter w(file);
  w.bytes(kMagic, sizeof kMagic);
  w.put(kVersion);
  w.put(static_cast<std::uint32_t>(d));
  w.put(static_cast<std::uint64_t>(n));
  w.put(total);
  for (const std::string* field : {&origin.method, &origin.made_from}) {
    w.put(static_cast<std::uint16_t>(field->size()));
    w.bytes(field->data(), field->size());
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Entry e = entry(i);
    const std::vector<float>& pl = payload(i);
    w.put(static_cast<std::int64_t>(e.frame));
    w.put(e.time);
    w.put(static_cast<std::uint8_t>(e.pose ? 1 : 0));
    if (e.pose) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) w.put((*e.pose)(r, c));
      }
    }
    w.put(static_cast<std::uint32_t>(pl.size()));
    w.bytes(key(i), 4 * d);
    if (!pl.empty()) w.bytes(pl.data(), 4 * pl.size());
  }
  const std::uint32_t crc = w.crc();
  w.bytes(&crc, sizeof crc);
  w.flush();
  file.commit();
}

Database Database::load(const std::filesystem::path& path, DatabaseConfig config) {
  const std::string p = path.string();
  if (!little_endian()) throw Error("database files are little-endian; this host is not", Error::Kind::Internal);
  const std::string data = read_file(path);
  const std::size_t size = data.size();
  const std::size_t mlen = std::min(size, sizeof kMagic);
  if (std::memcmp(data.data(), kMagic, mlen) != 0) throw file_error(p, "not a dsc database file (bad magic)");
  if (size < kHeaderBytes + 4) {
    throw file_error(p, "truncated: " + std::to_string(size) + " bytes, shorter than the header");
  }
  Reader hdr(data, kHeaderBytes, p);
  hdr.seek(sizeof kMagic);
  const auto version = hdr.get<std::uint32_t>("version");
  if (version != kVersion && version != kVersionWithoutOrigin) {
    throw file_error(p, "unsupported database version " + std::to_string(version) + " (this build reads " +
                            std::to_string(kVersionWithoutOrigin) + " and " + std::to_string(kVersion) + ")");
  }
  const auto dim = hdr.get<std::uint32_t>("dim");
  const auto count = hdr.get<std::uint64_t>("count");
  const auto total = hdr.get<std::uint64_t>("file size");
  if (total != size) {
    throw file_error(p, (size < total ? "truncated: " : "corrupt: ") + std::to_string(size) +
                            " bytes, the header says " + std::to_string(total));
  }
  std::uint32_t stored_crc;
  std::memcpy(&stored_crc, data.data() + size - 4, 4);
  if (crc32(data.data(), size - 4) != stored_crc) throw file_error(p, "checksum mismatch: the file is corrupt");
  if (dim == 0) throw file_error(p, "corrupt: dimension 0");
  if (dim > kMaxDim) {
    throw file_error(p, "corrupt: key dimension " + std::to_string(dim) + " exceeds the format's limit of " +
                            std::to_string(kMaxDim));
  }
  // Every entry takes at least 25 bytes + its key: a count the bytes cannot hold is refused
  // before anything is allocated for it.
  const std::uint64_t min_entry = 8 + 8 + 1 + 4 + 4 * std::uint64_t{dim};
  if (count > (size - kHeaderBytes - 4) / min_entry) {
    throw file_error(p, "corrupt: " + std::to_string(count) + " entries of dimension " + std::to_string(dim) +
                            " need more than the " + std::to_string(size) + " bytes of the file");
  }

  Reader in(data, size - 4, p);
  in.seek(kHeaderBytes);
  MapOrigin origin;
  if (version >= 2) {
    origin.method = in.text("origin method");
    origin.made_from = in.text("origin made_from");
  }
  Database db(dim, config);
  db.set_origin(std::move(origin));
  std::vector<float> key(dim);
  for (std::uint64_t i = 0; i < count; ++i) {
    const auto frame = in.get<std::int64_t>("entry");
    const auto time = in.get<double>("entry");
    const std::string where = "entry " + std::to_string(i) + ": ";
    if (frame < 0 || frame > kMaxFrameId) {
      throw file_error(p, "corrupt: " + where + "frame id " + std::to_string(frame) + " is outside [0, 2^62]");
    }
    if (!(std::fabs(time) <= kMaxTime)) {
      throw file_error(p, "corrupt: " + where + "time " + std::to_string(time) + " s is not a timestamp (|t| <= 1e11 s)");
    }
    const auto flags = in.get<std::uint8_t>("entry");
    std::optional<Eigen::Matrix4d> pose;
    if (flags & 1u) {
      Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) P(r, c) = in.get<double>("pose");
      }
      if (!P.allFinite()) throw file_error(p, "corrupt: " + where + "pose is not finite");
      pose = P;
    }
    const auto plen = in.get<std::uint32_t>("entry");
    in.floats(key.data(), dim, "key");
    if (plen > (size - in.pos()) / 4) throw file_error(p, "corrupt: payload runs past the end");
    std::vector<float> payload(plen);
    in.floats(payload.data(), plen, "payload");
    try {
      db.add(key, frame, time, pose, std::move(payload));
    } catch (const Error& e) {
      throw file_error(p, where + e.what());
    }
  }
  if (in.pos() != size - 4) throw file_error(p, "corrupt: bytes left after the last entry");
  return db;
}

}  // namespace dsc
