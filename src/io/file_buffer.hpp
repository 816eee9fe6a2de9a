#pragma once
// Private helpers of dsc_io: whole-file reads with one system call, record-size checks and the
// finite-point filter.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/error.hpp"
#include "dsc/point_cloud.hpp"

namespace dsc::io::detail {

// A regular file opened for reading; every failure throws dsc::Error naming the file
// ("no such file", "is a directory, not a file", "read failed: ...").
class InputFile {
 public:
  explicit InputFile(const std::filesystem::path& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  std::uint64_t size() const noexcept { return size_; }
  // Reads exactly `bytes` bytes from the current position (read(2) in a loop).
  void read(void* dst, std::uint64_t bytes);
  // Number of `record`-byte records; throws "size S is not a multiple of R-byte records".
  std::size_t record_count(std::size_t record) const;
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// The whole file as bytes.
std::string read_whole(const std::filesystem::path& path);

inline bool finite_point(const Point& p) {
  // v - v is 0 for finite v and NaN for NaN/inf: one test per coordinate, no libm calls.
  return (p.x - p.x) == 0.f && (p.y - p.y) == 0.f && (p.z - p.z) == 0.f;
}

// Drops points with a NaN or infinite coordinate (intensity is not checked), in place.
void drop_non_finite(std::vector<Point>& points);

// 'text' cut to 40 characters, for error messages.
std::string quote(const std::string& s);

}  // namespace dsc::io::detail
