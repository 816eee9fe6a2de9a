// sensor_msgs/PointCloud2 messages: the ROS 1 serialisation (decode_ros1_pointcloud2) and the
// ROS 2 CDR one (decode_cdr_pointcloud2, little and big endian), then their points
// (pointcloud2_points) and field list. The same bytes go through both decoders. Contract: a clean
// refusal naming the message, or a message whose data lies inside the buffer and finite points,
// no more than height x width and no more than the data holds (x alone takes 4 bytes a point).
// The same bytes also go through the Livox CustomMsg decoders (dsc/sources/livox.hpp): no more
// points than the bytes hold (19 a point), point_num equal to them, finite points out.
#include <string_view>

#include "dsc/sources/livox.hpp"
#include "dsc/sources/parse.hpp"
#include "fuzz_util.hpp"

namespace {

void check(const dsc::sources::PointCloud2& m, std::string_view bytes) {
  using namespace dsc;
  const char* b = bytes.data();
  if (m.data.size() > bytes.size() || (!m.data.empty() && (m.data.data() < b || m.data.data() + m.data.size() > b + bytes.size())))
    fuzz::finding("PointCloud2 data lies outside the message");
  sources::pointcloud2_fields(m);
  PointCloud c;
  if (!fuzz::accepts("fuzz.msg", [&] { c = sources::pointcloud2_points(m, "fuzz.msg"); })) return;
  fuzz::expect_finite_points(c, "pointcloud2_points");
  if (c.size() > std::uint64_t{m.height} * m.width) fuzz::finding("pointcloud2_points: more points than height x width");
  if (c.size() > m.data.size() / 4) fuzz::finding("pointcloud2_points: more points than the data holds");
}

void check_livox(const dsc::sources::LivoxCustomMsg& m, std::string_view bytes) {
  using namespace dsc;
  if (m.points.size() > bytes.size() / 19) fuzz::finding("Livox CustomMsg: more points than the message holds");
  if (m.points.size() != m.point_num) fuzz::finding("Livox CustomMsg: point_num differs from the points");
  const PointCloud c = sources::livox_points(m);
  fuzz::expect_finite_points(c, "livox_points");
  if (c.size() > m.points.size()) fuzz::finding("livox_points: more points than the message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dsc;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  sources::PointCloud2 m;
  if (fuzz::accepts("fuzz.msg", [&] { m = sources::decode_ros1_pointcloud2(bytes, "fuzz.msg"); })) check(m, bytes);
  if (fuzz::accepts("fuzz.msg", [&] { m = sources::decode_cdr_pointcloud2(bytes, "fuzz.msg"); })) check(m, bytes);
  sources::LivoxCustomMsg l;
  if (fuzz::accepts("fuzz.msg", [&] { l = sources::decode_ros1_livox_custom(bytes, "fuzz.msg"); })) check_livox(l, bytes);
  if (fuzz::accepts("fuzz.msg", [&] { l = sources::decode_cdr_livox_custom(bytes, "fuzz.msg"); })) check_livox(l, bytes);
  return 0;
}
