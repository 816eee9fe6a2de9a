#pragma once
// The large-declared-size harnesses (fuzz_*_large; docs/io.md, fuzzing): the fuzz input is not a
// file but the parameters of one. From them the harness writes a valid recording whose compressed
// chunk or message declares a large size honestly (or lies by a little or a lot): a stream of up
// to hundreds of MB that compresses to a few KB (a repeated unit of up to 64 bytes), made with
// libzstd / liblz4 / libbz2 while it is written, so the inputs are decompression bombs no 8 KiB
// input can be. What the stream holds: only the repeated unit; one PointCloud2 message whose
// point data is the repeated unit (an honest cloud of millions of points); a small message then
// the unit; or (MCAP) millions of tiny Message records. The reader runs with a
// max_chunk_bytes taken from the input too (64 KiB .. the 256 MiB default). Contract (with
// fuzz_recording.hpp's): frames or a bad-input dsc::Error naming the file, never a crash, within
// the memory limit fuzz.sh sets (-rss_limit_mb / -malloc_limit_mb 1024) and -timeout; and an
// honest message within the limit is read, not refused (the first two frames are read).
#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <cstring>
#include <functional>
#include <string>

#include "dsc/byte_order.hpp"
#include "fuzz_recording.hpp"

namespace dsc::fuzz::large {

// The fuzz bytes as parameters (zeros once they run out).
class Params {
 public:
  Params(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  std::uint8_t byte() { return pos_ < n_ ? p_[pos_++] : 0; }
  std::uint64_t bits(int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; i += 8) v |= std::uint64_t{byte()} << i;
    return n >= 64 ? v : v & ((std::uint64_t{1} << n) - 1);
  }
  // Log-uniform in [0, 2^max_exp]: an exponent, then 16 bits of mantissa.
  std::uint64_t size(int max_exp) {
    const int e = byte() % (max_exp + 1);
    const std::uint64_t m = bits(16);
    return e == 0 ? m & 1 : (std::uint64_t{1} << e) + (((std::uint64_t{1} << e) - 1) * m >> 16);
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

// A byte stream too big to hold: prefix, `filler` bytes of `unit` repeated, suffix.
struct Content {
  std::string prefix;
  std::string unit = std::string(1, '\0');
  std::uint64_t filler = 0;
  std::string suffix;
  std::uint64_t size() const { return prefix.size() + filler + suffix.size(); }
  // Calls emit(ptr, n) over the stream in pieces of at most about 1 MiB.
  void each(const std::function<void(const char*, std::size_t)>& emit) const {
    if (!prefix.empty()) emit(prefix.data(), prefix.size());
    if (filler > 0) {
      std::string block;
      while (block.size() < (1u << 20)) block += unit;  // whole units: every piece starts in phase
      for (std::uint64_t left = filler; left > 0;) {
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, block.size()));
        emit(block.data(), n);
        left -= n;
      }
    }
    if (!suffix.empty()) emit(suffix.data(), suffix.size());
  }
};

// The input's repeated unit: 1 to 64 bytes.
inline std::string read_unit(Params& in) {
  std::string unit;
  for (int k = 0, len = 1 + in.byte() % 64; k < len; ++k) unit += static_cast<char>(in.byte());
  return unit;
}

// `n` bytes of `unit` repeated.
inline std::string repeat(const std::string& unit, std::uint64_t n) {
  std::string s;
  while (s.size() < n) s += unit;
  return s.substr(0, static_cast<std::size_t>(n));
}

// The stream cut to `size` bytes (the filler shortened, the suffix dropped) where it is longer.
inline void cut(Content& c, std::uint64_t size) {
  if (size >= c.size()) return;
  const std::uint64_t head = std::min<std::uint64_t>(c.prefix.size(), size);
  c.prefix.resize(static_cast<std::size_t>(head));
  c.filler = size - head;
  c.suffix.clear();
}

enum class Codec { Zstd, Lz4, Bz2 };

// The compressed stream (a zstd frame stating its content size or not; an lz4 frame likewise; a
// bz2 stream), written piece by piece: memory is the compressed size.
inline std::string compress(Codec codec, const Content& c, bool sized, int level) {
  std::string out;
  if (codec == Codec::Zstd) {
    ZSTD_CCtx* z = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(z, ZSTD_c_compressionLevel, 1 + level % 3);
    if (sized) ZSTD_CCtx_setPledgedSrcSize(z, c.size());
    std::string buf(ZSTD_CStreamOutSize(), '\0');
    auto run = [&](const char* p, std::size_t n, ZSTD_EndDirective end) {
      ZSTD_inBuffer in{p, n, 0};
      for (;;) {
        ZSTD_outBuffer o{buf.data(), buf.size(), 0};
        const std::size_t left = ZSTD_compressStream2(z, &o, &in, end);
        if (ZSTD_isError(left)) finding(std::string("harness: zstd compression: ") + ZSTD_getErrorName(left));
        out.append(buf.data(), o.pos);
        if (end == ZSTD_e_end ? left == 0 : in.pos == in.size) break;
      }
    };
    c.each([&](const char* p, std::size_t n) { run(p, n, ZSTD_e_continue); });
    run(nullptr, 0, ZSTD_e_end);
    ZSTD_freeCCtx(z);
  } else if (codec == Codec::Lz4) {
    LZ4F_preferences_t prefs;
    std::memset(&prefs, 0, sizeof prefs);
    prefs.frameInfo.blockSizeID = LZ4F_max4MB;
    prefs.frameInfo.blockMode = level % 2 ? LZ4F_blockIndependent : LZ4F_blockLinked;
    prefs.frameInfo.contentSize = sized ? c.size() : 0;
    LZ4F_cctx* z = nullptr;
    if (LZ4F_isError(LZ4F_createCompressionContext(&z, LZ4F_VERSION))) finding("harness: no lz4 context");
    std::string buf(LZ4F_compressBound(1u << 21, &prefs) + LZ4F_HEADER_SIZE_MAX, '\0');
    auto check = [&](std::size_t r) {
      if (LZ4F_isError(r)) finding(std::string("harness: lz4 compression: ") + LZ4F_getErrorName(r));
      out.append(buf.data(), r);
    };
    check(LZ4F_compressBegin(z, buf.data(), buf.size(), &prefs));
    c.each([&](const char* p, std::size_t n) { check(LZ4F_compressUpdate(z, buf.data(), buf.size(), p, n, nullptr)); });
    check(LZ4F_compressEnd(z, buf.data(), buf.size(), nullptr));
    LZ4F_freeCompressionContext(z);
  } else {
    bz_stream s;
    std::memset(&s, 0, sizeof s);
    if (BZ2_bzCompressInit(&s, 1 + level % 9, 0, 0) != BZ_OK) finding("harness: no bz2 stream");
    std::string buf(1u << 16, '\0');
    auto run = [&](const char* p, std::size_t n, int action) {
      s.next_in = const_cast<char*>(p);
      s.avail_in = static_cast<unsigned int>(n);
      for (;;) {
        s.next_out = buf.data();
        s.avail_out = static_cast<unsigned int>(buf.size());
        const int rc = BZ2_bzCompress(&s, action);
        if (rc < 0) finding("harness: bz2 compression error " + std::to_string(rc));
        out.append(buf.data(), buf.size() - s.avail_out);
        if (action == BZ_FINISH ? rc == BZ_STREAM_END : s.avail_in == 0) break;
      }
    };
    c.each([&](const char* p, std::size_t n) { run(p, n, BZ_RUN); });
    run(nullptr, 0, BZ_FINISH);
    BZ2_bzCompressEnd(&s);
  }
  return out;
}

// A sensor_msgs/PointCloud2 (ROS 1 serialisation, or CDR little-endian with its encapsulation
// header) of `data_len` bytes of point data, split as Content: prefix (everything before the
// data bytes), the data (filled by the caller's unit), suffix (is_dense).
struct CloudLayout {
  std::uint32_t point_step = 16, height = 1, width = 0, row_step = 0;
  bool float64 = false, intensity = true;
};

inline CloudLayout cloud_layout(Params& in, std::uint64_t data_len) {
  CloudLayout l;
  l.float64 = in.byte() % 4 == 0;
  const std::uint32_t coords = l.float64 ? 24 : 12;
  const std::uint8_t step = in.byte();
  l.intensity = step % 2 == 0;
  l.point_step = coords + (l.intensity ? 4 : 0) + (step >> 1) % 21;
  l.height = 1 + in.byte() % 4;
  const std::uint64_t per_row = data_len / l.height / l.point_step;
  l.width = static_cast<std::uint32_t>(std::min<std::uint64_t>(per_row, 0xffffffffu));
  l.row_step = static_cast<std::uint32_t>(std::min<std::uint64_t>(data_len / l.height, 0xffffffffu));
  return l;
}

inline void cloud_parts(const CloudLayout& l, std::uint64_t data_len, bool cdr, Content& c) {
  std::string& s = c.prefix;
  const std::size_t base = s.size() + (cdr ? 4 : 0);  // CDR aligns relative to after the encapsulation
  auto align = [&](std::size_t a) {
    if (cdr)
      while ((s.size() - base) % a) s += '\0';
  };
  auto str = [&](const std::string& v) {
    align(4);
    dsc::append_bytes<std::uint32_t>(s, static_cast<std::uint32_t>(v.size() + (cdr ? 1 : 0)));
    s += v;
    if (cdr) s += '\0';
  };
  auto u32 = [&](std::uint32_t v) {
    align(4);
    dsc::append_bytes<std::uint32_t>(s, v);
  };
  if (cdr) s += std::string("\0\1\0\0", 4);
  if (!cdr) u32(7);  // seq
  u32(1700000000);
  u32(5);
  str("lidar");
  u32(l.height);
  u32(l.width);
  const std::uint8_t type = l.float64 ? 8 : 7;
  const std::uint32_t w = l.float64 ? 8 : 4;
  u32(l.intensity ? 4 : 3);
  const char* names[] = {"x", "y", "z", "intensity"};
  for (std::uint32_t k = 0; k < (l.intensity ? 4u : 3u); ++k) {
    str(names[k]);
    u32(k < 3 ? k * w : 3 * w);
    s += static_cast<char>(k < 3 ? type : 7);
    u32(1);
  }
  s += '\0';  // is_bigendian
  u32(l.point_step);
  u32(l.row_step);
  u32(static_cast<std::uint32_t>(std::min<std::uint64_t>(data_len, 0xffffffffu)));
  c.filler = data_len;
  c.suffix = std::string(1, '\1');  // is_dense
}

// What the compressed stream holds.
enum class Kind { Filler, Cloud, SmallCloudThenFiller, TinyMessages };

struct Plan {
  std::uint64_t limit = 0;   // InputOptions::max_chunk_bytes
  Kind kind = Kind::Filler;
  std::uint64_t want = 0;    // the size the stream would have (before the cap below)
  std::uint64_t declared = 0;
  bool sized = true;         // the compressed frame states its content size
  int level = 0;
  bool honest() const { return declared == want && capped == want; }
  std::uint64_t capped = 0;  // what the stream really holds: at most a little past what the reader may decode
};

// Mostly 64 KiB .. 64 MiB (fast executions), one time in 8 the 256 MiB default.
inline std::uint64_t read_limit(Params& in) {
  const std::uint8_t b = in.byte();
  return b % 8 == 0 ? std::uint64_t{256} << 20 : std::uint64_t{1} << (16 + b % 11);
}

// The declared size against the real one: mostly honest, else off by one either way, or unrelated.
inline std::uint64_t read_declared(Params& in, std::uint64_t want, int max_exp) {
  switch (in.byte() % 8) {
    case 4: return want + 1;
    case 5: return want > 0 ? want - 1 : 0;
    case 6: return in.size(max_exp);
    default: return want;
  }
}

// The most the stream holds: a reader refuses a declared size above the limit before decoding,
// and stops one byte past the declared size, so more than that costs the harness time and shows
// nothing.
inline std::uint64_t cap(std::uint64_t want, std::uint64_t declared, std::uint64_t limit) {
  if (declared > limit) return std::min<std::uint64_t>(want, 1u << 16);
  return std::min(want, declared + (std::uint64_t{1} << 20));
}

// A zstd frame whose header states `declared` bytes and that holds a few (RLE blocks of zeros):
// what a reader must refuse by the header alone.
inline std::string zstd_declaring(std::uint64_t declared) {
  std::string f;
  dsc::append_bytes<std::uint32_t>(f, 0xFD2FB528u);
  f += '\xC0';  // an 8-byte content size, not single-segment
  f += '\x38';  // a 2^17-byte window
  dsc::append_bytes<std::uint64_t>(f, declared);
  const std::uint32_t block = 1u | (1u << 1) | (4096u << 3);  // the last block, RLE, 4096 bytes
  f.append(reinterpret_cast<const char*>(&block), 3);
  f += '\0';
  return f;
}

// Reads `path` (written by the caller) as fuzz_recording.hpp does, with `limit` as
// max_chunk_bytes; where the plan is an honest cloud within the limit, refusing it is a finding.
inline void read_large(const std::filesystem::path& path, const char* format, const Plan& plan) {
  const std::string p = path.string();
  sources::InputOptions options;
  options.format = format;
  options.max_chunk_bytes = plan.limit;
  const bool must_read = plan.honest() && plan.kind == Kind::Cloud && plan.want <= plan.limit;
  // DSC_FUZZ_LARGE_VERBOSE=1: each input's plan and outcome on stderr.
  static const bool verbose = std::getenv("DSC_FUZZ_LARGE_VERBOSE") != nullptr;
  if (verbose)
    std::fprintf(stderr, "%s: kind %d, limit %llu, size %llu, declared %llu, holds %llu%s\n", format, static_cast<int>(plan.kind),
                 static_cast<unsigned long long>(plan.limit), static_cast<unsigned long long>(plan.want),
                 static_cast<unsigned long long>(plan.declared), static_cast<unsigned long long>(plan.capped),
                 must_read ? " (must be read)" : "");
  auto refused = [&](const char* what) {
    if (must_read) finding(std::string(format) + ": an honest message within the limit is refused " + what);
  };
  sources::OpenedSource in;
  if (!accepts(p, [&] { in = sources::open_input(path, options); }, p + " (message ")) {
    refused("at opening");
    return;
  }
  if (in.source->size() != in.source->trajectory().times.size()) finding(std::string(format) + ": not one time per frame");
  if (verbose) std::fprintf(stderr, "  opens: %zu frames\n", in.source->size());
  for (std::size_t i = 0; i < std::min<std::size_t>(in.source->size(), 2); ++i) {
    PointCloud c;
    if (accepts(p, [&] { c = in.source->frame(i); }, p + " (message ")) {
      expect_finite_points(c, format);
      if (verbose) std::fprintf(stderr, "  frame %zu: %zu points\n", i, c.size());
    } else {
      refused("as a frame");
    }
  }
}

}  // namespace dsc::fuzz::large
