#pragma once
// The descriptor file (".dscd") written by `dsc describe --out`: every descriptor of one method
// over one sequence, in one little-endian binary file, for programs built on the library
// (read_descriptor_file). The `dsc` tool does not read it back: `dsc eval` and `dsc loop`
// describe scans themselves and keep their own cache (docs/io.md, file formats).
//
// Format, version 1 (all integers little-endian, no padding, no alignment):
//
//   offset  size      content
//   0       4         magic "DSCD"
//   4       4         u32 format version (1)
//   8       4         u32 L: byte length of the method name (1 .. 256)
//   12      L         method name, UTF-8, not terminated (e.g. "dsc", "sc")
//   12+L    4         u32 rows of one descriptor (>= 1)
//   16+L    4         u32 cols of one descriptor (>= 1)
//   20+L    8         u64 count of descriptors
//   28+L    count x   { u64 frame index; float32 values[rows * cols] (row-major) }
//
// The file is exactly 28 + L + count * (8 + 4 * rows * cols) bytes; the reader refuses a wrong
// magic, an unknown version, a bad name length, zero rows/cols, a truncated file and trailing
// bytes, each with a dsc::Error naming the file. Only Descriptor::values are stored, which is the
// whole descriptor of DSC (its retrieval key is its values); a method whose key or aux data
// differ from its values would need them recomputed.
// The writer goes through AtomicFile: a failed write never leaves a partial file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dsc/method.hpp"

namespace dsc::io {

struct DescriptorFile {
  static constexpr std::uint32_t kVersion = 1;
  static constexpr std::uint32_t kMaxMethodName = 256;

  std::string method;           // Method::name()
  std::uint32_t rows = 0;       // shape of one descriptor
  std::uint32_t cols = 0;
  std::vector<std::uint64_t> frames;  // frame index of each descriptor (KittiSequence::frame_index)
  std::vector<float> values;          // frames.size() * rows * cols, descriptor after descriptor

  std::size_t size() const noexcept { return frames.size(); }
  std::size_t stride() const noexcept { return std::size_t{rows} * cols; }
  const float* data(std::size_t k) const { return values.data() + k * stride(); }

  // Appends one descriptor; the first one fixes rows/cols, later ones must match (else
  // dsc::Error, Kind::Internal).
  void append(std::uint64_t frame, const Descriptor& d);
  // Descriptor k with rows, cols and values (key and aux empty).
  Descriptor descriptor(std::size_t k) const;
};

void write_descriptor_file(const std::filesystem::path& path, const DescriptorFile& file);  // atomic
DescriptorFile read_descriptor_file(const std::filesystem::path& path);

}  // namespace dsc::io
