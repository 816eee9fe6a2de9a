// ROS 2 bags in sqlite3 storage: a .db3 file through sources::open_input (topics, messages,
// CDR PointCloud2 rows). sqlite3 checks the file's structure; what is fuzzed here is what dsc
// does with what a valid or damaged database returns (missing tables, NULL and mistyped columns,
// odd topic types, short blobs). Contract: see fuzz_recording.hpp.
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dsc::fuzz::read_recording(data, size, "input.db3", "ros2");
  return 0;
}
