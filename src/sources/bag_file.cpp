#include "bag_file.hpp"

#include "recording.hpp"

#include <bzlib.h>
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>

namespace dsc::sources::detail {

PositionalFile::PositionalFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    const int e = errno;
    throw file_error(path, e == ENOENT ? std::string("no such file") : std::string("cannot open: ") + std::strerror(e));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw file_error(path, "is not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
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

std::string decompress(const std::string& codec, std::string compressed, std::uint64_t size, const std::string& name) {
  if (codec == "none" || codec.empty()) {
    if (compressed.size() != size)
      throw file_error(name, "chunk of " + std::to_string(compressed.size()) + " bytes, its header says " + std::to_string(size));
    return compressed;
  }
  constexpr std::uint64_t kMaxChunk = std::uint64_t{1} << 32;
  if (size > kMaxChunk) throw file_error(name, "chunk of " + std::to_string(size) + " bytes: corrupt header");
  std::string out(static_cast<std::size_t>(size), '\0');
  if (codec == "bz2") {
    unsigned int len = static_cast<unsigned int>(size);
    const int rc = BZ2_bzBuffToBuffDecompress(out.data(), &len, compressed.data(),
                                              static_cast<unsigned int>(compressed.size()), 0, 0);
    if (rc != BZ_OK || len != size)
      throw file_error(name, "bz2 chunk does not decompress (bzlib error " + std::to_string(rc) + ", " + std::to_string(len) +
                                 " of " + std::to_string(size) + " bytes)");
    return out;
  }
  if (codec == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw Error("lz4: no context", Error::Kind::Internal);
    std::size_t in_pos = 0, out_pos = 0;
    std::size_t ret = 1;
    while (in_pos < compressed.size() && ret != 0) {
      std::size_t src = compressed.size() - in_pos, dst = out.size() - out_pos;
      ret = LZ4F_decompress(ctx, out.data() + out_pos, &dst, compressed.data() + in_pos, &src, nullptr);
      if (LZ4F_isError(ret)) {
        const std::string e = LZ4F_getErrorName(ret);
        LZ4F_freeDecompressionContext(ctx);
        throw file_error(name, "lz4 chunk does not decompress: " + e);
      }
      in_pos += src;
      out_pos += dst;
      if (src == 0 && dst == 0) break;
    }
    LZ4F_freeDecompressionContext(ctx);
    if (out_pos != size)
      throw file_error(name, "lz4 chunk decompresses to " + std::to_string(out_pos) + " bytes, its header says " +
                                 std::to_string(size));
    return out;
  }
  if (codec == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), compressed.data(), compressed.size());
    if (ZSTD_isError(n) || n != size)
      throw file_error(name, std::string("zstd chunk does not decompress: ") +
                                 (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size"));
    return out;
  }
  throw file_error(name, "chunk compression '" + codec + "' is not supported (none, bz2, lz4, zstd)");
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
  while (entries_.size() > capacity_) entries_.pop_back();
  return data;
}

}  // namespace dsc::sources::detail
