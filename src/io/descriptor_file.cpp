#include "dsc/byte_order.hpp"
#include "dsc/descriptor_file.hpp"

#include <cstring>
#include <string>
#include <utility>

#include "dsc/atomic_file.hpp"
#include "dsc/error.hpp"
#include "file_buffer.hpp"

namespace dsc::io {

namespace {

constexpr char kMagic[4] = {'D', 'S', 'C', 'D'};
constexpr std::uint64_t kFixedHeader = 28;  // header bytes besides the method name

// Bounds-checked little-endian reader over the file's bytes.
class Cursor {
 public:
  Cursor(const std::filesystem::path& path, const std::string& bytes) : path_(path), bytes_(bytes) {}

  void need(std::uint64_t n, const char* what) const {
    if (bytes_.size() - pos_ < n) {
      throw file_error(path_.string(), std::string("truncated descriptor file: ") + what + " needs " +
                                           std::to_string(n) + " bytes at offset " + std::to_string(pos_) +
                                           ", the file has " + std::to_string(bytes_.size()) + " bytes");
    }
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  const char* take(std::size_t n, const char* what) {
    need(n, what);
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::filesystem::path& path_;
  const std::string& bytes_;
  std::size_t pos_ = 0;
};

Error internal(const std::filesystem::path& path, const std::string& what) {
  return Error(path.string() + ": " + what, Error::Kind::Internal);
}

}  // namespace

void DescriptorFile::append(std::uint64_t frame, const Descriptor& d) {
  if (frames.empty() && values.empty() && rows == 0 && cols == 0) {
    rows = d.rows;
    cols = d.cols;
  }
  if (d.rows != rows || d.cols != cols || d.values.size() != stride()) {
    throw Error("descriptor of frame " + std::to_string(frame) + " is " + std::to_string(d.rows) + "x" +
                    std::to_string(d.cols) + " with " + std::to_string(d.values.size()) + " values; the file holds " +
                    std::to_string(rows) + "x" + std::to_string(cols),
                Error::Kind::Internal);
  }
  frames.push_back(frame);
  values.insert(values.end(), d.values.begin(), d.values.end());
}

Descriptor DescriptorFile::descriptor(std::size_t k) const {
  if (k >= frames.size()) throw Error("descriptor " + std::to_string(k) + " out of range", Error::Kind::Internal);
  Descriptor d;
  d.rows = rows;
  d.cols = cols;
  d.values.assign(data(k), data(k) + stride());
  return d;
}

void write_descriptor_file(const std::filesystem::path& path, const DescriptorFile& f) {
  if (f.method.empty() || f.method.size() > DescriptorFile::kMaxMethodName)
    throw internal(path, "method name must be 1.." + std::to_string(DescriptorFile::kMaxMethodName) + " bytes");
  if (f.rows == 0 || f.cols == 0) throw internal(path, "descriptor shape must be at least 1x1");
  if (f.values.size() != f.frames.size() * f.stride()) {
    throw internal(path, std::to_string(f.values.size()) + " values for " + std::to_string(f.frames.size()) +
                             " descriptors of " + std::to_string(f.rows) + "x" + std::to_string(f.cols));
  }
  std::string head(kMagic, sizeof kMagic);
  dsc::append_bytes<std::uint32_t>(head, DescriptorFile::kVersion);
  dsc::append_bytes<std::uint32_t>(head, static_cast<std::uint32_t>(f.method.size()));
  head += f.method;
  dsc::append_bytes<std::uint32_t>(head, f.rows);
  dsc::append_bytes<std::uint32_t>(head, f.cols);
  dsc::append_bytes<std::uint64_t>(head, f.frames.size());
  // One buffer, one write: 4541 DSC descriptors are 4.7 MB.
  const std::size_t record = sizeof(std::uint64_t) + f.stride() * sizeof(float);
  std::string bytes = std::move(head);
  std::size_t pos = bytes.size();
  bytes.resize(pos + f.frames.size() * record);
  for (std::size_t k = 0; k < f.frames.size(); ++k, pos += record) {
    std::memcpy(&bytes[pos], &f.frames[k], sizeof(std::uint64_t));
    std::memcpy(&bytes[pos + sizeof(std::uint64_t)], f.data(k), f.stride() * sizeof(float));
  }
  AtomicFile out(path);
  out.write(bytes.data(), bytes.size());
  out.commit();
}

DescriptorFile read_descriptor_file(const std::filesystem::path& path) {
  const std::string bytes = detail::read_whole(path);
  Cursor c(path, bytes);
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw file_error(path.string(), "not a descriptor file (no \"DSCD\" magic)");
  c.take(sizeof kMagic, "magic");
  const auto version = c.get<std::uint32_t>("format version");
  if (version != DescriptorFile::kVersion) {
    throw file_error(path.string(), "descriptor file format version " + std::to_string(version) +
                                        " is not supported (this build reads version " +
                                        std::to_string(DescriptorFile::kVersion) + ")");
  }
  DescriptorFile f;
  const auto name_len = c.get<std::uint32_t>("method name length");
  if (name_len == 0 || name_len > DescriptorFile::kMaxMethodName)
    throw file_error(path.string(), "bad method name length " + std::to_string(name_len));
  f.method.assign(c.take(name_len, "method name"), name_len);
  f.rows = c.get<std::uint32_t>("rows");
  f.cols = c.get<std::uint32_t>("cols");
  const auto count = c.get<std::uint64_t>("descriptor count");
  if (f.rows == 0 || f.cols == 0)
    throw file_error(path.string(), "bad descriptor shape " + std::to_string(f.rows) + "x" + std::to_string(f.cols));
  constexpr std::uint64_t kMaxStride = std::uint64_t{1} << 28;  // 1 GiB a descriptor: surely corrupt beyond
  const std::uint64_t stride = std::uint64_t{f.rows} * f.cols;  // < 2^64: rows, cols < 2^32
  if (stride > kMaxStride)
    throw file_error(path.string(), "implausible descriptor shape " + std::to_string(f.rows) + "x" + std::to_string(f.cols));
  const std::uint64_t record = 8 + 4 * stride;
  const std::uint64_t body = bytes.size() - c.pos();
  const bool truncated = count > body / record;  // count * record > body, without overflow
  if (truncated || count * record != body) {
    const std::uint64_t max_count = (~std::uint64_t{0} - kFixedHeader - name_len) / record;
    const std::string expected = count <= max_count ? std::to_string(kFixedHeader + name_len + count * record)
                                                    : std::string("more than 2^64");
    throw file_error(path.string(), std::string(truncated ? "truncated" : "trailing bytes in") + " descriptor file: " +
                                        std::to_string(count) + " descriptors of " + std::to_string(f.rows) + "x" +
                                        std::to_string(f.cols) + " need " + expected + " bytes, the file has " +
                                        std::to_string(bytes.size()));
  }
  f.frames.resize(static_cast<std::size_t>(count));
  f.values.resize(static_cast<std::size_t>(count) * f.stride());
  for (std::size_t k = 0; k < f.frames.size(); ++k) {
    std::memcpy(&f.frames[k], c.take(8, "frame index"), 8);
    std::memcpy(f.values.data() + k * f.stride(), c.take(f.stride() * 4, "values"), f.stride() * 4);
  }
  return f;
}

}  // namespace dsc::io
