#pragma once
// Private helpers of the bag readers: positional reads of a file shared by threads, a small cache
// of decompressed chunks, and the message list a bag is indexed into.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "dsc/error.hpp"
#include "recording.hpp"

namespace dsc::sources::detail {

// A file read with pread(2): any thread, any offset, no shared position.
class PositionalFile {
 public:
  // `shown`: the name errors give (default: path; the compressed file a copy was made from).
  explicit PositionalFile(const std::string& path, const std::string& shown = {});
  ~PositionalFile();
  PositionalFile(const PositionalFile&) = delete;
  PositionalFile& operator=(const PositionalFile&) = delete;

  std::uint64_t size() const noexcept { return size_; }
  const std::string& path() const noexcept { return path_; }
  // Exactly n bytes at offset; "truncated ...: <what> needs N bytes at offset O, the file has S".
  std::string read(std::uint64_t offset, std::uint64_t n, const char* what) const;

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// A chunk to decompress: where it lies in the file (for messages) and what its header declares.
struct ChunkSpec {
  std::size_t index = 0;       // the chunk's number in the file, from 0
  std::uint64_t offset = 0;    // file offset of the chunk record
  std::uint64_t size = 0;      // uncompressed bytes its header declares
  std::string codec;           // "none" / "" , "bz2", "lz4" (LZ4 frame), "zstd"
  std::string describe() const;  // "chunk 3 (at offset 1234)"
};

// Refuses a chunk whose declared size is above `limit` (InputOptions::max_chunk_bytes) before
// anything is read or allocated: "<name>: chunk 3 (at offset 1234) declares N bytes
// uncompressed, more than the limit of L bytes a chunk (...)".
void check_chunk_size(const ChunkSpec& chunk, std::uint64_t limit, const std::string& name);

// Decompresses `compressed` into exactly chunk.size bytes (checked against `limit` first). The
// output grows as the decoder fills it, never beyond chunk.size + 1 bytes, so memory follows what
// the data truly decompresses to; errors name `name` and the chunk.
std::string decompress(const ChunkSpec& chunk, std::string compressed, std::uint64_t limit, const std::string& name);

// The zstd frames of one message (a ROS 2 bag compressed by message) decompressed into at most
// `limit` bytes: a frame header that declares more is refused before anything is decoded, data
// that declares no size is decoded into a buffer that stops one byte past the limit. Errors name
// `name` (the file and the message).
std::string zstd_decompress_message(const std::string& compressed, std::uint64_t limit, const std::string& name);

// Whether `bytes` begin with a zstd frame's magic number (28 b5 2f fd): a CDR message begins with
// its encapsulation header (00 00/01 ...), never with it.
bool is_zstd_frame(const std::string& bytes);

// Decompresses the zstd file `from` into the open file `to_fd` (streamed through small buffers),
// at most `limit` bytes (and no more than the free space of `to_dir`, less a margin): a frame
// header declaring more is refused before anything is written. Errors name `from`.
void zstd_decompress_file(const std::filesystem::path& from, int to_fd, const std::filesystem::path& to_dir,
                          std::uint64_t limit);

// A storage file compressed by file (NAME.db3.zstd, NAME.mcap.zstd) decompressed into a
// temporary file in TMPDIR (zstd_decompress_file's bounds, `limit` bytes at most), handed to `use`
// by path, and unlinked when `use` returns: `use` opens it (sqlite, a PositionalFile), and nothing
// is left on disk, whatever ends the process later.
void with_decompressed_copy(const std::filesystem::path& file, std::uint64_t limit,
                            const std::function<void(const std::string& copy)>& use);

// Whether a ROS 2 bag (a folder with metadata.yaml, or one storage file) is compressed by file:
// metadata.yaml's compression_mode FILE, or a file named *.zstd. A compression_format other than
// zstd (or a mode other than FILE / MESSAGE) is an error naming metadata.yaml.
bool ros2_compressed_by_file(const std::filesystem::path& path);

// The last few chunks decompressed, shared by threads (the loop's workers read neighbouring
// frames, which lie in the same chunk): at most `capacity` chunks and `max_bytes` bytes (the
// newest chunk is always kept).
class ChunkCache {
 public:
  using Loader = std::function<std::string(std::size_t chunk)>;
  ChunkCache(Loader loader, std::uint64_t max_bytes, std::size_t capacity = 4)
      : loader_(std::move(loader)), capacity_(capacity), max_bytes_(max_bytes) {}
  std::shared_ptr<const std::string> get(std::size_t chunk) const;

 private:
  Loader loader_;
  std::size_t capacity_;
  std::uint64_t max_bytes_;
  mutable std::mutex mutex_;
  mutable std::list<std::pair<std::size_t, std::shared_ptr<const std::string>>> entries_;  // most recent first
};

// The name of a bag (a file's stem, a folder's name) and what identifies its storage files.
std::string bag_name(const std::filesystem::path& path);
std::string bag_identity(const std::vector<std::filesystem::path>& files, const std::string& topic);

// Opens a ROS 2 bag (a storage file, or a folder of them with extension `ext`) as a Bag, a
// Recording constructed from (files, name, options, InputInfo&).
template <typename Bag>
OpenedSource open_ros2_bag(const fs::path& path, const InputOptions& options, const char* kind, const char* ext,
                           const char* times) {
  const auto files = ros2_bag_files(path, ext);
  OpenedSource o;
  o.info.kind = kind;
  o.info.path = path;
  auto bag = std::make_shared<Bag>(files, bag_name(path), options, o.info);
  o.info.times = times;
  const std::string identity = bag_identity(files, o.info.topic);
  return finish_recording(std::move(bag), std::move(o), options, identity);
}

// One message of the chosen topic: where it lies and when it was recorded.
struct MessageRef {
  double time = 0;            // seconds (record / log time)
  std::size_t chunk = 0;      // index into the bag's chunks
  std::uint64_t offset = 0;   // byte offset in the decompressed chunk (or in the file, unchunked)
  std::uint64_t size = 0;     // bytes of the serialised message where known (0: from the record)
};

}  // namespace dsc::sources::detail
