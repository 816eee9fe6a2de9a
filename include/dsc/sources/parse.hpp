#pragma once
// The byte-level parsers behind the recording readers of dsc_sources, each over a buffer in
// memory, so that tests and fuzzers can call them directly. Every one throws dsc::Error (bad
// input) whose message starts with `name` on malformed input, and never reads out of bounds.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "dsc/point_cloud.hpp"

namespace dsc::sources {

// A time-stamped pose: world <- sensor, t in seconds.
struct StampedPose {
  double t = 0;
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
};

// TUM trajectory text: "t x y z qx qy qz qw" a line; '#' comments and blank lines skipped.
std::vector<StampedPose> parse_tum(std::string_view text, const std::string& name);
// MulRan global_pose.csv: "t_ns,r11,r12,r13,x,r21,r22,r23,y,r31,r32,r33,z" a line.
std::vector<StampedPose> parse_mulran_poses(std::string_view text, const std::string& name);
// NCLT groundtruth_*.csv: "utime,x,y,z,roll,pitch,yaw" a line (rows with NaN are skipped).
std::vector<StampedPose> parse_nclt_groundtruth(std::string_view text, const std::string& name);

// One PointFields entry of sensor_msgs/PointCloud2.
struct PointField {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  // 1 INT8 2 UINT8 3 INT16 4 UINT16 5 INT32 6 UINT32 7 FLOAT32 8 FLOAT64
  std::uint32_t count = 1;
};

// A sensor_msgs/PointCloud2 message; `data` points into the buffer it was decoded from.
struct PointCloud2 {
  double stamp = 0;  // header.stamp, seconds
  std::int64_t stamp_sec = 0;      // header.stamp exactly: seconds (ROS 1 uint32, ROS 2 int32)
  std::uint32_t stamp_nanosec = 0;  // and nanoseconds
  std::string frame_id;
  std::uint32_t height = 0, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::string_view data;
  bool is_dense = false;
};

// ROS 1 serialisation of sensor_msgs/PointCloud2 (little-endian, no alignment).
PointCloud2 decode_ros1_pointcloud2(std::string_view bytes, const std::string& name);
// ROS 2 CDR serialisation (4-byte encapsulation header: CDR_BE / CDR_LE, then aligned fields).
PointCloud2 decode_cdr_pointcloud2(std::string_view bytes, const std::string& name);
// The points of a PointCloud2: fields x y z (FLOAT32 or FLOAT64, any offset, any point_step /
// row_step, either endianness), optional intensity (any numeric type); NaN / inf points dropped.
// Throws naming `name` when x, y or z is missing or the data is shorter than height x row_step.
PointCloud pointcloud2_points(const PointCloud2& msg, const std::string& name);
// "x:float32", ... of the message's fields, for `dsc info`.
std::vector<std::string> pointcloud2_fields(const PointCloud2& msg);

}  // namespace dsc::sources

namespace dsc::sources {

// A ROS 1 bag record header: fields "name=value", each prefixed by its u32 length.
struct BagField {
  std::string name;
  std::string value;
};
std::vector<BagField> parse_ros1_header(std::string_view bytes, const std::string& name);

// The records of a ROS 1 bag byte range (a decompressed chunk, or the index section): each
// record's header fields and data, in order.
struct BagRecord {
  std::vector<BagField> header;
  std::string_view data;
  std::uint64_t offset = 0;  // of the record in `bytes`
};
std::vector<BagRecord> parse_ros1_records(std::string_view bytes, const std::string& name);

}  // namespace dsc::sources

namespace dsc::sources {

// MCAP records (https://mcap.dev/spec): opcode u8, length u64, content. parse_mcap_records splits
// a byte range (the data section after the 8-byte magic, or a decompressed chunk) into records;
// a record whose length overruns the range is an error naming `name` ("truncated MCAP ...").
struct McapRecord {
  std::uint8_t op = 0;
  std::string_view content;
  std::uint64_t offset = 0;  // of the record's opcode in `bytes`
};
std::vector<McapRecord> parse_mcap_records(std::string_view bytes, const std::string& name, bool stop_at_data_end = true);

}  // namespace dsc::sources
