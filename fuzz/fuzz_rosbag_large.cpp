// ROS 1 bags with a large chunk declared honestly (fuzz_large.hpp): one lz4 or bz2 chunk holding
// filler, one PointCloud2 message of the declared size, or a small one then filler; the index
// says one message at offset 0 of the chunk.
#include <utility>
#include <vector>

#include "fuzz_large.hpp"

namespace {

using namespace dsc::fuzz::large;
using Fields = std::vector<std::pair<std::string, std::string>>;

std::string fields(const Fields& f) {
  std::string h;
  for (const auto& [k, v] : f) {
    dsc::append_bytes<std::uint32_t>(h, static_cast<std::uint32_t>(k.size() + 1 + v.size()));
    h += k + "=" + v;
  }
  return h;
}

// A record's bytes before its data (of `n` bytes).
std::string head(const Fields& f, std::uint64_t n) {
  const std::string h = fields(f);
  std::string r;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(h.size()));
  r += h;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(n));
  return r;
}

template <typename T>
std::string le(T v) {
  std::string s;
  dsc::append_bytes<T>(s, v);
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Params in(data, size);
  Plan plan;
  const std::uint8_t mode = in.byte();
  const bool bz2 = mode % 2;
  plan.kind = static_cast<Kind>((mode >> 1) % 3);
  plan.level = mode >> 3;
  plan.limit = read_limit(in);
  std::uint64_t n = in.size(32);
  Content c;
  c.unit = read_unit(in);
  // libbz2 compresses a unit of several bytes at some MB/s: those streams stay under 16 MiB (runs
  // of one byte, which it compresses fast, take any size).
  if (bz2 && c.unit.find_first_not_of(c.unit[0]) != std::string::npos) n %= std::uint64_t{16} << 20;
  const Fields msg_fields{{"op", le<std::uint8_t>(2)}, {"conn", le<std::uint32_t>(0)}, {"time", le<std::uint64_t>(5)}};
  if (plan.kind == Kind::Filler) {
    c.filler = n;
  } else {
    const std::uint64_t data_len = plan.kind == Kind::Cloud ? n : n % 4096;
    const CloudLayout l = cloud_layout(in, data_len);
    Content cloud;
    cloud_parts(l, data_len, false, cloud);
    c.prefix = head(msg_fields, cloud.size()) + cloud.prefix;
    if (plan.kind == Kind::Cloud) {
      c.filler = data_len;
      c.suffix = cloud.suffix;
    } else {
      c.prefix += repeat(c.unit, data_len) + cloud.suffix;
      c.filler = n;
    }
  }
  plan.want = c.size();
  plan.declared = std::min<std::uint64_t>(read_declared(in, plan.want, 32), 0xffffffffu);  // a u32 field
  plan.capped = cap(plan.want, plan.declared, plan.limit);
  cut(c, plan.capped);
  const std::string z = compress(bz2 ? Codec::Bz2 : Codec::Lz4, c, true, plan.level);

  const std::string magic = "#ROSBAG V2.0\n";
  const std::uint64_t chunk_pos = magic.size() + 4096;
  std::string body = head({{"op", le<std::uint8_t>(5)}, {"compression", bz2 ? "bz2" : "lz4"},
                           {"size", le(static_cast<std::uint32_t>(plan.declared))}},
                          z.size()) + z;
  const std::string entry = le<std::uint64_t>(5) + le<std::uint32_t>(0);
  body += head({{"op", le<std::uint8_t>(4)}, {"ver", le<std::uint32_t>(1)}, {"conn", le<std::uint32_t>(0)}, {"count", le<std::uint32_t>(1)}},
               entry.size()) + entry;
  const std::uint64_t index_pos = chunk_pos + body.size();
  const std::string conn = fields({{"topic", "/points"}, {"type", "sensor_msgs/PointCloud2"}});
  body += head({{"op", le<std::uint8_t>(7)}, {"conn", le<std::uint32_t>(0)}, {"topic", "/points"}}, conn.size()) + conn;
  const std::string counts = le<std::uint32_t>(0) + le<std::uint32_t>(1);
  body += head({{"op", le<std::uint8_t>(6)}, {"ver", le<std::uint32_t>(1)}, {"chunk_pos", le(chunk_pos)},
                {"start_time", le<std::uint64_t>(5)}, {"end_time", le<std::uint64_t>(5)}, {"count", le<std::uint32_t>(1)}},
               counts.size()) + counts;
  const Fields bag{{"op", le<std::uint8_t>(3)}, {"index_pos", le(index_pos)}, {"conn_count", le<std::uint32_t>(1)},
                   {"chunk_count", le<std::uint32_t>(1)}};
  const std::size_t pad = 4096 - head(bag, 0).size();  // the bag header record padded to 4096 bytes, as rosbag writes it
  const std::string file = magic + head(bag, pad) + std::string(pad, ' ') + body;
  const auto path = dsc::fuzz::write_input("large.bag", reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  read_large(path, "rosbag", plan);
  return 0;
}
