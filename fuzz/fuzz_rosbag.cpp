// ROS 1 bags (format 2.0; raw, bz2 and lz4 chunks): the whole file through sources::open_input
// (index, chunk headers, decompression, PointCloud2 messages), and the same bytes after the magic
// through parse_ros1_records. Contract: see fuzz_recording.hpp; records lie inside the buffer, in
// order.
#include <string_view>

#include "dsc/sources/parse.hpp"
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  fuzz::read_recording(data, size, "input.bag", "rosbag");
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bytes.remove_prefix(std::min<std::size_t>(13, size));
  std::vector<sources::BagRecord> records;
  if (fuzz::accepts("fuzz.bag", [&] { records = sources::parse_ros1_records(bytes, "fuzz.bag"); })) {
    std::uint64_t end = 0;
    for (const auto& r : records) {
      if (r.offset < end || r.data.data() < bytes.data() || r.data.data() + r.data.size() > bytes.data() + bytes.size())
        fuzz::finding("parse_ros1_records: a record outside the buffer or out of order");
      end = static_cast<std::uint64_t>(r.data.data() + r.data.size() - bytes.data());
    }
  }
  return 0;
}
