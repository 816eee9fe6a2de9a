// MCAP files (uncompressed, lz4 and zstd chunks; channels and schemas in or out of chunks): the
// whole file through sources::open_input, and the same bytes after the magic through
// parse_mcap_records. Contract: see fuzz_recording.hpp; records lie inside the buffer, in order.
#include <string_view>

#include "dsc/sources/parse.hpp"
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  fuzz::read_recording(data, size, "input.mcap", "mcap");
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bytes.remove_prefix(std::min<std::size_t>(8, size));
  for (bool stop : {true, false}) {
    std::vector<sources::McapRecord> records;
    if (!fuzz::accepts("fuzz.mcap", [&] { records = sources::parse_mcap_records(bytes, "fuzz.mcap", stop); })) continue;
    std::uint64_t end = 0;
    for (const auto& r : records) {
      if (r.offset < end || r.content.data() < bytes.data() ||
          r.content.data() + r.content.size() > bytes.data() + bytes.size())
        fuzz::finding("parse_mcap_records: a record outside the buffer or out of order");
      end = static_cast<std::uint64_t>(r.content.data() + r.content.size() - bytes.data());
    }
  }
  return 0;
}
