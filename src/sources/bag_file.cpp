#include "bag_file.hpp"

#include "dsc/files.hpp"
#include "recording.hpp"

#include <bzlib.h>
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace dsc::sources::detail {

PositionalFile::PositionalFile(const std::string& path) : path_(path) {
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

}  // namespace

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
    ZSTD_DCtx* ctx = ZSTD_createDCtx();
    if (!ctx) throw Error("zstd: no context", Error::Kind::Internal);
    ZSTD_inBuffer in{compressed.data(), compressed.size(), 0};
    std::size_t ret = 1;
    while (!(ret == 0 && in.pos == in.size)) {  // every frame, as ZSTD_decompress
      if (out.room() == 0 && !out.grow()) break;
      ZSTD_outBuffer o{out.next(), out.room(), 0};
      const std::size_t in_before = in.pos;
      ret = ZSTD_decompressStream(ctx, &o, &in);
      if (ZSTD_isError(ret)) break;
      out.produced(o.pos);
      if (o.pos == 0 && in.pos == in_before) break;  // no progress: the data ends early
    }
    ZSTD_freeDCtx(ctx);
    if (!ZSTD_isError(ret) && out.used() > size) throw file_error(name, wrong_size("zstd", out.used(), size));
    if (ZSTD_isError(ret) || ret != 0 || in.pos != in.size || out.used() != size)
      throw file_error(name, std::string("zstd data does not decompress: ") +
                                 (ZSTD_isError(ret) ? ZSTD_getErrorName(ret) : wrong_size("zstd", out.used(), size)));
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
