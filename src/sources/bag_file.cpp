#include "bag_file.hpp"

#include "dsc/files.hpp"
#include "recording.hpp"

#include <bzlib.h>
#include <fcntl.h>
#include <stdlib.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>
#include <vector>

namespace dsc::sources::detail {

PositionalFile::PositionalFile(const std::string& path, const std::string& shown) : path_(shown.empty() ? path : shown) {
  fd_ = open_regular_file(path, &size_);  // O_NONBLOCK: a FIFO named like a bag is refused, not waited on
}

PositionalFile::~PositionalFile() { ::close(fd_); }

std::string PositionalFile::read(std::uint64_t offset, std::uint64_t n, const char* what) const {
  if (offset > size_ || size_ - offset < n)
    throw file_error(path_, std::string("truncated file: ") + what + " needs " + std::to_string(n) + " bytes at offset " +
                                std::to_string(offset) + ", the file has " + std::to_string(size_));
  std::string out(static_cast<std::size_t>(n), '\0');
  std::uint64_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd_, out.data() + done, static_cast<std::size_t>(n - done), static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      throw file_error(path_, std::string("read failed: ") + std::strerror(errno));
    }
    if (r == 0) throw file_error(path_, "file shrank while being read");
    done += static_cast<std::uint64_t>(r);
  }
  return out;
}

namespace {

// The output of a decoder, grown as the decoder fills it (doubling, from a guess of a few times the
// compressed size) up to one byte more than `size`, the uncompressed size the chunk's header
// states: a header claiming gigabytes costs only what the data really decompresses to, and a
// chunk that decompresses to more than its header says is caught by the spare byte.
class Output {
 public:
  Output(std::uint64_t size, std::size_t compressed)
      : cap_(size + 1), out_(static_cast<std::size_t>(std::min<std::uint64_t>(cap_, std::uint64_t{compressed} * 4 + 4096)), '\0') {}
  char* next() { return out_.data() + used_; }
  std::size_t room() const { return out_.size() - used_; }
  void produced(std::size_t n) { used_ += n; }
  std::size_t used() const { return used_; }
  // Room for more output; false when the buffer has reached size + 1 bytes.
  bool grow() {
    if (out_.size() >= cap_) return false;
    out_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(cap_, std::uint64_t{out_.size()} * 2)));
    return true;
  }
  std::string take() {
    out_.resize(used_);
    return std::move(out_);
  }

 private:
  std::uint64_t cap_;
  std::string out_;
  std::size_t used_ = 0;
};

// "lz4 data decompresses to 6967 bytes, its header says 4096" / "... to more than the 4096 bytes
// its header says" (the decoder is stopped one byte past the declared size).
std::string wrong_size(const char* codec, std::size_t used, std::uint64_t size) {
  return std::string(codec) + " data decompresses to " +
         (used > size ? "more than the " + std::to_string(size) + " bytes its header says"
                      : std::to_string(used) + " bytes, its header says " + std::to_string(size));
}

// Every zstd frame of `compressed` into `out`, until the data ends or `out` is full at its cap.
struct ZstdResult {
  std::size_t ret = 1;       // the last ZSTD_decompressStream result (0: a frame ended)
  bool all_input = false;    // every byte of the input was consumed
  bool complete() const { return !ZSTD_isError(ret) && ret == 0 && all_input; }
};

ZstdResult zstd_into(const std::string& compressed, Output& out) {
  ZSTD_DCtx* ctx = ZSTD_createDCtx();
  if (!ctx) throw Error("zstd: no context", Error::Kind::Internal);
  ZSTD_inBuffer in{compressed.data(), compressed.size(), 0};
  ZstdResult r;
  while (!(r.ret == 0 && in.pos == in.size)) {  // every frame, as ZSTD_decompress
    if (out.room() == 0 && !out.grow()) break;
    ZSTD_outBuffer o{out.next(), out.room(), 0};
    const std::size_t in_before = in.pos;
    r.ret = ZSTD_decompressStream(ctx, &o, &in);
    if (ZSTD_isError(r.ret)) break;
    out.produced(o.pos);
    if (o.pos == 0 && in.pos == in_before) break;  // no progress: the data ends early
  }
  ZSTD_freeDCtx(ctx);
  r.all_input = in.pos == in.size;
  return r;
}

std::string limit_text(std::uint64_t limit) {
  return "the limit of " + std::to_string(limit) + " bytes (InputOptions::max_chunk_bytes, --max-chunk-mib)";
}

}  // namespace

bool is_zstd_frame(const std::string& bytes) {
  return bytes.size() >= 4 && static_cast<unsigned char>(bytes[0]) == 0x28 && static_cast<unsigned char>(bytes[1]) == 0xb5 &&
         static_cast<unsigned char>(bytes[2]) == 0x2f && static_cast<unsigned char>(bytes[3]) == 0xfd;
}

std::string zstd_decompress_message(const std::string& compressed, std::uint64_t limit, const std::string& name) {
  // The sizes the frames declare, summed (unknown where one declares none).
  unsigned long long declared = 0;
  bool known = true;
  for (std::size_t at = 0; at < compressed.size() && known;) {
    const char* p = compressed.data() + at;
    const std::size_t left = compressed.size() - at;
    const unsigned long long n = ZSTD_getFrameContentSize(p, left);
    const std::size_t frame = ZSTD_findFrameCompressedSize(p, left);
    if (n == ZSTD_CONTENTSIZE_ERROR || ZSTD_isError(frame))
      throw file_error(name, "not zstd data (a damaged or truncated compressed message?)");
    if (n == ZSTD_CONTENTSIZE_UNKNOWN) known = false;
    else declared = n > ~0ull - declared ? ~0ull : declared + n;  // (saturated: beyond any limit)
    at += frame;
  }
  if (known && declared > limit)
    throw file_error(name, "zstd data declares " + std::to_string(declared) + " bytes uncompressed, more than " +
                               limit_text(limit));
  const std::uint64_t size = known ? declared : limit;
  Output out(size, compressed.size());
  const ZstdResult r = zstd_into(compressed, out);
  if (ZSTD_isError(r.ret)) throw file_error(name, std::string("zstd data does not decompress: ") + ZSTD_getErrorName(r.ret));
  if (out.used() > size)
    throw file_error(name, known ? "zstd data decompresses to more than the " + std::to_string(size) + " bytes it declares"
                                 : "zstd data decompresses to more than " + limit_text(limit));
  if (!r.complete()) throw file_error(name, "zstd data ends early (a truncated compressed message?)");
  if (known && out.used() != size) throw file_error(name, wrong_size("zstd", out.used(), size));
  return out.take();
}

void zstd_decompress_file(const std::filesystem::path& from, int to_fd, const std::filesystem::path& to_dir,
                          std::uint64_t limit) {
  const std::string name = from.string();
  std::uint64_t in_size = 0;
  const int in_fd = open_regular_file(from, &in_size);
  const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{in_fd};
  if (!ctx) throw Error("zstd: no context", Error::Kind::Internal);
  // What the temporary may take: the limit, and the free space of its file system less 64 MiB.
  std::error_code ec;
  const std::filesystem::space_info space = std::filesystem::space(to_dir, ec);
  constexpr std::uint64_t kMargin = std::uint64_t{64} << 20;
  const std::uint64_t room = ec ? limit : (space.available > kMargin ? space.available - kMargin : 0);
  // n: the size the first frame declares, or (streaming) the bytes written so far.
  auto too_big = [&](std::uint64_t n, bool declared) {
    if (n <= limit && n <= room) return;
    const std::string bound =
        n > limit ? "the limit of " + std::to_string(limit) + " bytes (InputOptions::max_file_bytes, --max-file-mib)"
                  : "the " + std::to_string(room) + " bytes free in " + to_dir.string() +
                        " less a margin (TMPDIR chooses the folder)";
    throw file_error(name, declared ? "the compressed storage file declares " + std::to_string(n) +
                                          " bytes uncompressed, more than " + bound
                                    : "the compressed storage file decompresses to more than " + bound);
  };
  auto emit = [&](const char* p, std::size_t n) {
    for (std::size_t done = 0; done < n;) {
      const ssize_t w = ::write(to_fd, p + done, n - done);
      if (w < 0) {
        if (errno == EINTR) continue;
        throw file_error(name, std::string("cannot write its decompressed copy: ") + std::strerror(errno));
      }
      done += static_cast<std::size_t>(w);
    }
  };
  std::vector<char> in_buf(ZSTD_DStreamInSize()), out_buf(ZSTD_DStreamOutSize());
  std::uint64_t read_total = 0, written = 0;
  bool first = true;
  std::size_t ret = 1;
  while (true) {
    const ssize_t got = ::read(in_fd, in_buf.data(), in_buf.size());
    if (got < 0) {
      if (errno == EINTR) continue;
      throw file_error(name, std::string("read failed: ") + std::strerror(errno));
    }
    if (got == 0) break;
    read_total += static_cast<std::uint64_t>(got);
    if (first) {  // the first frame's declared size, where its header has one, before any output
      first = false;
      const unsigned long long declared = ZSTD_getFrameContentSize(in_buf.data(), static_cast<std::size_t>(got));
      if (declared == ZSTD_CONTENTSIZE_ERROR) throw file_error(name, "not zstd data (is this a compressed ROS 2 storage file?)");
      if (declared != ZSTD_CONTENTSIZE_UNKNOWN) too_big(declared, true);
    }
    ZSTD_inBuffer in{in_buf.data(), static_cast<std::size_t>(got), 0};
    while (in.pos < in.size) {
      ZSTD_outBuffer o{out_buf.data(), out_buf.size(), 0};
      ret = ZSTD_decompressStream(ctx.get(), &o, &in);
      if (ZSTD_isError(ret)) throw file_error(name, std::string("zstd data does not decompress: ") + ZSTD_getErrorName(ret));
      written += o.pos;
      too_big(written, false);
      emit(out_buf.data(), o.pos);
    }
  }
  // Output still buffered in the decoder (a frame's last block), then the frame must have ended.
  while (ret != 0) {
    ZSTD_inBuffer in{nullptr, 0, 0};
    ZSTD_outBuffer o{out_buf.data(), out_buf.size(), 0};
    ret = ZSTD_decompressStream(ctx.get(), &o, &in);
    if (ZSTD_isError(ret)) throw file_error(name, std::string("zstd data does not decompress: ") + ZSTD_getErrorName(ret));
    if (o.pos == 0) break;
    written += o.pos;
    too_big(written, false);
    emit(out_buf.data(), o.pos);
  }
  if (read_total == 0) throw file_error(name, "empty file (is this a compressed ROS 2 storage file?)");
  if (ret != 0) throw file_error(name, "zstd data ends early (a truncated compressed storage file?)");
}

void with_decompressed_copy(const std::filesystem::path& file, std::uint64_t limit,
                            const std::function<void(const std::string& copy)>& use) {
  namespace fs = std::filesystem;
  fs::path dir;
  try {
    dir = fs::temp_directory_path();
  } catch (const fs::filesystem_error& e) {
    throw file_error(file.string(), std::string("no folder for its decompressed copy: ") + e.what());
  }
  std::string tmpl = (dir / ("dsc-ros2-XXXXXX" + file.stem().extension().string())).string();
  const int fd = ::mkstemps(tmpl.data(), static_cast<int>(file.stem().extension().string().size()));
  if (fd < 0)
    throw file_error(file.string(), "cannot create its decompressed copy in " + dir.string() + ": " + std::strerror(errno));
  struct Temporary {
    int fd;
    std::string path;
    ~Temporary() {
      ::close(fd);
      ::unlink(path.c_str());
    }
  } tmp{fd, tmpl};
  zstd_decompress_file(file, tmp.fd, dir, limit);
  use(tmp.path);
}

bool ros2_compressed_by_file(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return path.extension() == ".zstd";
  const fs::path meta = path / "metadata.yaml";
  if (!fs::exists(meta, ec)) return false;
  // metadata.yaml's compression_format and compression_mode ("" where absent or empty).
  std::string format, mode;
  const std::string text = read_text(meta, std::size_t{1} << 20);
  for (std::size_t at = 0; at < text.size();) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(at, end - at);
    at = end + 1;
    line.erase(0, line.find_first_not_of(" \t"));
    for (auto [key, value] : {std::pair<const char*, std::string*>{"compression_format:", &format}, {"compression_mode:", &mode}}) {
      if (line.rfind(key, 0) != 0) continue;
      std::string v = line.substr(std::strlen(key));
      v.erase(0, v.find_first_not_of(" \t"));
      v.erase(v.find_last_not_of(" \t\r") + 1);
      if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) v = v.substr(1, v.size() - 2);
      *value = v;
    }
  }
  if (!format.empty() && format != "zstd")
    throw file_error(meta.string(), "compression_format '" + format + "' is not supported (zstd, or none)");
  if (format.empty() || mode == "NONE") return false;
  if (mode != "FILE" && mode != "MESSAGE")
    throw file_error(meta.string(), "compression_mode '" + mode + "' is not one of FILE, MESSAGE");
  return mode == "FILE";
}

std::string ChunkSpec::describe() const {
  return "chunk " + std::to_string(index) + " (at offset " + std::to_string(offset) + ")";
}

void check_chunk_size(const ChunkSpec& chunk, std::uint64_t limit, const std::string& name) {
  if (chunk.size > limit)
    throw file_error(name, chunk.describe() + " declares " + std::to_string(chunk.size) +
                               " bytes uncompressed, more than the limit of " + std::to_string(limit) +
                               " bytes a chunk (InputOptions::max_chunk_bytes, --max-chunk-mib; recorders write chunks of a few MB)");
}

std::string decompress(const ChunkSpec& chunk, std::string compressed, std::uint64_t limit, const std::string& file) {
  check_chunk_size(chunk, limit, file);
  const std::string& codec = chunk.codec;
  const std::uint64_t size = chunk.size;
  const std::string name = file + ": " + chunk.describe();
  if (codec == "none" || codec.empty()) {
    if (compressed.size() != size)
      throw Error(name + ": " + std::to_string(compressed.size()) + " bytes, its header says " + std::to_string(size));
    return compressed;
  }
  Output out(size, compressed.size());
  if (codec == "bz2") {
    constexpr std::size_t kMaxStep = 1u << 30;  // bzlib counts in unsigned int
    bz_stream s{};
    if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) throw Error("bz2: no decompression stream", Error::Kind::Internal);
    std::size_t in_pos = 0;
    int rc = BZ_OK;
    while (rc == BZ_OK) {
      if (out.room() == 0 && !out.grow()) break;
      const std::size_t in_step = std::min(compressed.size() - in_pos, kMaxStep);
      const std::size_t out_step = std::min(out.room(), kMaxStep);
      s.next_in = compressed.data() + in_pos;
      s.avail_in = static_cast<unsigned int>(in_step);
      s.next_out = out.next();
      s.avail_out = static_cast<unsigned int>(out_step);
      rc = BZ2_bzDecompress(&s);
      in_pos += in_step - s.avail_in;
      out.produced(out_step - s.avail_out);
      if (rc == BZ_OK && s.avail_in == in_step && s.avail_out == out_step) break;  // no progress: the data ends early
    }
    BZ2_bzDecompressEnd(&s);
    if (out.used() > size) throw file_error(name, wrong_size("bz2", out.used(), size));
    if (rc != BZ_STREAM_END || out.used() != size)
      throw file_error(name, "bz2 data does not decompress (bzlib error " + std::to_string(rc) + ", " + std::to_string(out.used()) +
                                 (out.used() > size ? "+" : "") + " of " + std::to_string(size) + " bytes)");
    return out.take();
  }
  if (codec == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw Error("lz4: no context", Error::Kind::Internal);
    std::size_t in_pos = 0;
    std::size_t ret = 1;
    while (ret != 0) {
      if (out.room() == 0 && !out.grow()) break;
      std::size_t src = compressed.size() - in_pos, dst = out.room();
      ret = LZ4F_decompress(ctx, out.next(), &dst, compressed.data() + in_pos, &src, nullptr);
      if (LZ4F_isError(ret)) {
        const std::string e = LZ4F_getErrorName(ret);
        LZ4F_freeDecompressionContext(ctx);
        throw file_error(name, "lz4 data does not decompress: " + e);
      }
      in_pos += src;
      out.produced(dst);
      if (src == 0 && dst == 0) break;
    }
    LZ4F_freeDecompressionContext(ctx);
    if (out.used() != size) throw file_error(name, wrong_size("lz4", out.used(), size));
    return out.take();
  }
  if (codec == "zstd") {
    const ZstdResult r = zstd_into(compressed, out);
    if (!ZSTD_isError(r.ret) && out.used() > size) throw file_error(name, wrong_size("zstd", out.used(), size));
    if (!r.complete() || out.used() != size)
      throw file_error(name, std::string("zstd data does not decompress: ") +
                                 (ZSTD_isError(r.ret) ? ZSTD_getErrorName(r.ret) : wrong_size("zstd", out.used(), size)));
    return out.take();
  }
  throw file_error(name, "compression '" + codec + "' is not supported (none, bz2, lz4, zstd)");
}

std::string bag_name(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) return path.stem().string();
  const auto abs = std::filesystem::absolute(path, ec).lexically_normal();
  return abs.filename().empty() ? abs.parent_path().filename().string() : abs.filename().string();
}

std::string bag_identity(const std::vector<std::filesystem::path>& files, const std::string& topic) {
  std::string identity;
  for (const auto& f : files) identity += file_identity(f) + "|";
  return identity + topic;
}

std::shared_ptr<const std::string> ChunkCache::get(std::size_t chunk) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.begin(); it != entries_.end(); ++it)
      if (it->first == chunk) {
        entries_.splice(entries_.begin(), entries_, it);
        return entries_.front().second;
      }
  }
  auto data = std::make_shared<const std::string>(loader_(chunk));  // outside the lock: threads decompress in parallel
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.emplace_front(chunk, data);
  std::uint64_t bytes = 0;
  std::size_t keep = 0;
  for (const auto& e : entries_) {
    bytes += e.second->size();
    if (keep > 0 && (keep >= capacity_ || bytes > max_bytes_)) break;
    ++keep;
  }
  entries_.resize(keep);
  return data;
}

}  // namespace dsc::sources::detail
