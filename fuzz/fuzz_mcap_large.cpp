// MCAP with a large chunk or message declared honestly (fuzz_large.hpp): one zstd or lz4 chunk,
// or one top-level Message whose data is a zstd frame (a ROS 2 bag compressed by message),
// holding filler, one PointCloud2 of the declared size, a small one then filler, or millions of
// tiny Message records.
#include "fuzz_large.hpp"

namespace {

using namespace dsc::fuzz::large;

std::string record(std::uint8_t op, const std::string& content) {
  std::string r(1, static_cast<char>(op));
  dsc::append_bytes<std::uint64_t>(r, content.size());
  return r + content;
}

std::string str(const std::string& s) {
  std::string r;
  dsc::append_bytes<std::uint32_t>(r, static_cast<std::uint32_t>(s.size()));
  return r + s;
}

// A Message record's bytes before its data (on channel 1), for data of `n` bytes.
std::string message_head(std::uint64_t n, std::uint64_t time) {
  std::string c;
  dsc::append_bytes<std::uint16_t>(c, 1);
  dsc::append_bytes<std::uint32_t>(c, 0);
  dsc::append_bytes<std::uint64_t>(c, time);
  dsc::append_bytes<std::uint64_t>(c, time);
  std::string r(1, '\x05');
  dsc::append_bytes<std::uint64_t>(r, c.size() + n);
  return r + c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Params in(data, size);
  Plan plan;
  const std::uint8_t mode = in.byte();
  const int where = mode % 3;  // 0: zstd chunk, 1: lz4 chunk, 2: top-level message of a zstd frame
  plan.kind = static_cast<Kind>((mode >> 2) % (where == 2 ? 3 : 4));
  plan.sized = (mode >> 4) % 4 != 0;
  plan.level = mode >> 6;
  plan.limit = read_limit(in);
  const std::uint64_t n = in.size(33);
  Content c;
  c.unit = read_unit(in);
  const bool chunked = where != 2;
  if (plan.kind == Kind::Cloud || plan.kind == Kind::SmallCloudThenFiller) {
    const std::uint64_t data_len = plan.kind == Kind::Cloud ? n : n % 4096;
    const CloudLayout l = cloud_layout(in, data_len);
    Content cloud;
    cloud_parts(l, data_len, true, cloud);
    const std::uint64_t msg = cloud.size();
    if (chunked) c.prefix = message_head(msg, 1000);
    c.prefix += cloud.prefix;
    if (plan.kind == Kind::Cloud) {
      c.filler = data_len;
      c.suffix = cloud.suffix;
    } else {  // the small cloud's data from the unit too, then n bytes of filler
      c.prefix += repeat(c.unit, data_len) + cloud.suffix;
      c.filler = n;
    }
  } else if (plan.kind == Kind::TinyMessages) {  // records of 0..33 data bytes
    const std::size_t k = in.byte() % 34;
    c.unit = message_head(k, 1000) + c.unit.substr(0, std::min(k, c.unit.size()));
    c.unit.resize(31 + k, '\0');
    c.filler = n / c.unit.size() * c.unit.size();
  } else {
    c.filler = n;
  }
  plan.want = c.size();
  plan.declared = read_declared(in, plan.want, 33);
  plan.capped = cap(plan.want, plan.declared, plan.limit);
  cut(c, plan.capped);
  const std::string z = compress(where == 1 ? Codec::Lz4 : Codec::Zstd, c, plan.sized, plan.level);

  const std::string magic("\x89MCAP0\r\n", 8);
  std::string file = magic + record(0x01, str("ros2") + str("dsc-fuzz"));
  std::string schema;
  dsc::append_bytes<std::uint16_t>(schema, 1);
  schema += str("sensor_msgs/msg/PointCloud2") + str("ros2msg") + str("");
  file += record(0x03, schema);
  std::string channel;
  dsc::append_bytes<std::uint16_t>(channel, 1);
  dsc::append_bytes<std::uint16_t>(channel, 1);
  channel += str("/points") + str("cdr");
  dsc::append_bytes<std::uint32_t>(channel, 0);
  file += record(0x04, channel);
  if (chunked) {
    std::string chunk;
    dsc::append_bytes<std::uint64_t>(chunk, 1000);
    dsc::append_bytes<std::uint64_t>(chunk, 1000);
    dsc::append_bytes<std::uint64_t>(chunk, plan.declared);
    dsc::append_bytes<std::uint32_t>(chunk, 0);
    chunk += str(where == 1 ? "lz4" : "zstd");
    dsc::append_bytes<std::uint64_t>(chunk, z.size());
    file += record(0x06, chunk + z);
  } else {
    file += message_head(z.size(), 1000) + z;
  }
  std::string footer(20, '\0');
  file += record(0x0F, std::string(4, '\0')) + record(0x02, footer) + magic;
  const auto path = dsc::fuzz::write_input("large.mcap", reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  read_large(path, "mcap", plan);
  return 0;
}
