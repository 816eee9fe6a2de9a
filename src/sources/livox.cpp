// Livox CustomMsg: the ROS 1 and ROS 2 (CDR) serialisations, and its points.
#include "dsc/sources/livox.hpp"

#include <cmath>

#include "dsc/error.hpp"
#include "dsc/sources/parse.hpp"
#include "message_reader.hpp"
#include "recording.hpp"

namespace dsc::sources {

namespace {

// Every CustomPoint takes 19 bytes serialised (ROS 1; 20 in CDR, aligned, but the last one 19).
constexpr std::size_t kPointBytes = 19;

LivoxCustomMsg decode(detail::MessageReader& r, bool cdr, const std::string& name) {
  LivoxCustomMsg m;
  if (!cdr) r.get<std::uint32_t>("header.seq");
  const double sec = cdr ? static_cast<double>(r.get<std::int32_t>("header.stamp.sec"))
                         : static_cast<double>(r.get<std::uint32_t>("header.stamp.sec"));
  m.stamp = sec + 1e-9 * r.get<std::uint32_t>("header.stamp.nanosec");
  m.frame_id = r.string("header.frame_id");
  m.timebase = r.get<std::uint64_t>("timebase");
  m.point_num = r.get<std::uint32_t>("point_num");
  m.lidar_id = r.get<std::uint8_t>("lidar_id");
  r.bytes(3, "rsvd");
  const auto n = r.get<std::uint32_t>("points");
  if (n > r.left() / kPointBytes + 1)  // (+1: a CDR reader may not have aligned yet)
    throw file_error(name, "truncated Livox CustomMsg message: " + std::to_string(n) + " points need " +
                               std::to_string(std::uint64_t{n} * kPointBytes) + " bytes, " + std::to_string(r.left()) +
                               " are left");
  if (n != m.point_num)
    throw file_error(name, "Livox CustomMsg: point_num is " + std::to_string(m.point_num) + " but the message holds " +
                               std::to_string(n) + " points");
  m.points.resize(n);
  for (LivoxPoint& p : m.points) {
    p.offset_time = r.get<std::uint32_t>("point offset_time");
    p.x = r.get<float>("point x");
    p.y = r.get<float>("point y");
    p.z = r.get<float>("point z");
    p.reflectivity = r.get<std::uint8_t>("point reflectivity");
    p.tag = r.get<std::uint8_t>("point tag");
    p.line = r.get<std::uint8_t>("point line");
  }
  return m;
}

}  // namespace

bool is_livox_custom_type(const std::string& type) {
  return type == "livox_ros_driver/CustomMsg" || type == "livox_ros_driver2/CustomMsg" ||
         type == "livox_ros_driver/msg/CustomMsg" || type == "livox_ros_driver2/msg/CustomMsg" ||
         type == "livox_interfaces/msg/CustomMsg";
}

LivoxCustomMsg decode_ros1_livox_custom(std::string_view bytes, const std::string& name) {
  detail::MessageReader r = detail::ros1_reader(bytes, name, "Livox CustomMsg");
  return decode(r, false, name);
}

LivoxCustomMsg decode_cdr_livox_custom(std::string_view bytes, const std::string& name) {
  detail::MessageReader r = detail::cdr_reader(bytes, name, "Livox CustomMsg");
  return decode(r, true, name);
}

PointCloud livox_points(const LivoxCustomMsg& msg) {
  PointCloud cloud;
  cloud.points.reserve(msg.points.size());
  for (const LivoxPoint& p : msg.points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      cloud.points.push_back({p.x, p.y, p.z, static_cast<float>(p.reflectivity)});
  return cloud;
}

std::vector<std::string> livox_fields() {
  return {"x:float32", "y:float32", "z:float32", "reflectivity:uint8", "tag:uint8", "line:uint8", "offset_time:uint32"};
}

namespace detail {

LidarDecoder::LidarDecoder(const InputInfo& info, bool cdr) : cdr_(cdr) {
  for (const TopicInfo& t : info.topics)
    if (t.name == info.topic) livox_ = is_livox_custom_type(t.type);
}

PointCloud LidarDecoder::points(std::string_view bytes, const std::string& name) const {
  if (livox_) return livox_points(cdr_ ? decode_cdr_livox_custom(bytes, name) : decode_ros1_livox_custom(bytes, name));
  return pointcloud2_points(cdr_ ? decode_cdr_pointcloud2(bytes, name) : decode_ros1_pointcloud2(bytes, name), name);
}

std::vector<std::string> LidarDecoder::fields(std::string_view bytes, const std::string& name) const {
  if (livox_) {
    (void)(cdr_ ? decode_cdr_livox_custom(bytes, name) : decode_ros1_livox_custom(bytes, name));  // a first message that decodes
    return livox_fields();
  }
  return pointcloud2_fields(cdr_ ? decode_cdr_pointcloud2(bytes, name) : decode_ros1_pointcloud2(bytes, name));
}

}  // namespace detail

}  // namespace dsc::sources
