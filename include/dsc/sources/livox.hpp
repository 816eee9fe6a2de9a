#pragma once
// Livox CustomMsg (livox_ros_driver/CustomMsg, livox_ros_driver2/CustomMsg and their ROS 2 forms
// .../msg/CustomMsg): what Livox LiDARs (Mid-360, Avia, HAP, ...) record instead of PointCloud2.
//
//   std_msgs/Header header
//   uint64 timebase            # time of the first point, ns
//   uint32 point_num
//   uint8 lidar_id
//   uint8[3] rsvd
//   CustomPoint[] points       # uint32 offset_time (ns after timebase), float32 x y z,
//                              # uint8 reflectivity, uint8 tag, uint8 line
//
// The decoders work over a buffer in memory (tests and fuzzers call them directly) and throw
// dsc::Error (bad input) whose message starts with `name` on malformed input; they never read out
// of bounds nor allocate more points than the bytes can hold.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "dsc/point_cloud.hpp"

namespace dsc::sources {

struct LivoxPoint {
  std::uint32_t offset_time = 0;  // ns after the message's timebase
  float x = 0.f, y = 0.f, z = 0.f;
  std::uint8_t reflectivity = 0;
  std::uint8_t tag = 0;
  std::uint8_t line = 0;  // laser line (ring)
};

struct LivoxCustomMsg {
  double stamp = 0;  // header.stamp, seconds
  std::string frame_id;
  std::uint64_t timebase = 0;
  std::uint32_t point_num = 0;
  std::uint8_t lidar_id = 0;
  std::vector<LivoxPoint> points;
};

// livox_ros_driver/CustomMsg, livox_ros_driver2/CustomMsg (ROS 1), livox_ros_driver/msg/CustomMsg,
// livox_ros_driver2/msg/CustomMsg, livox_interfaces/msg/CustomMsg (ROS 2).
bool is_livox_custom_type(const std::string& type);

// ROS 1 serialisation (little-endian, packed) and ROS 2 CDR (4-byte encapsulation header, aligned
// fields). A point_num other than the number of points is an error.
LivoxCustomMsg decode_ros1_livox_custom(std::string_view bytes, const std::string& name);
LivoxCustomMsg decode_cdr_livox_custom(std::string_view bytes, const std::string& name);

// The points as a scan: x y z, intensity = reflectivity (0..255, as Livox's PointCloud2 output
// gives it); points that are not finite are dropped.
PointCloud livox_points(const LivoxCustomMsg& msg);

// The fields of every CustomMsg, for `dsc info`: "x:float32", ..., "offset_time:uint32".
std::vector<std::string> livox_fields();

}  // namespace dsc::sources
