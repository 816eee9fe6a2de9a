#pragma once
// ROS 2 over DDS without ROS 2: point clouds in and loop closures out on the DDS topics of a ROS 2
// system, through Eclipse Cyclone DDS (its C API; component dsc_ros2, DSC_WITH_ROS2_DDS).
//
// ROS 2 names its DDS topics rt/<topic> and its types <package>::msg::dds_::<Type>_; the samples
// are XCDR1, the CDR of ROS 2 bags, so a received sensor_msgs/msg/PointCloud2 goes through the
// same decoder as a bag's (sources::decode_cdr_pointcloud2, sources::pointcloud2_points).
//
//   dsc::ros2::Participant dds(dsc::ros2::domain_id(std::getenv("ROS_DOMAIN_ID")));
//   dsc::ros2::CloudSubscriber points(dds, "/points", dsc::ros2::sensor_data_qos());
//   dsc::ros2::LoopPublisher loops(dds, "/dsc");  // /dsc/loop_pose and /dsc/loop_closure
//   while (...) if (auto c = points.next(0.1)) { ... loops.publish(dsc::ros2::loop_message(...)); }
//
// Nothing here prints or exits: errors are dsc::Error naming the topic.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/point_cloud.hpp"
#include "dsc/pose_graph.hpp"

namespace dsc::ros2 {

// The DDS type names of the messages (ROS 2's naming, as rmw_cyclonedds_cpp registers them).
extern const char* const kPointCloud2Type;               // sensor_msgs::msg::dds_::PointCloud2_
extern const char* const kPoseWithCovarianceStampedType;  // geometry_msgs::msg::dds_::PoseWithCovarianceStamped_
extern const char* const kLoopClosureType;               // dsc_msgs::msg::dds_::LoopClosure_

// "/points" or "points" -> "rt/points". Throws dsc::Error for a name ROS 2 would refuse (empty,
// characters other than letters, digits, '_' and '/', a segment starting with a digit, "//").
std::string dds_topic(const std::string& ros_topic);
// The ROS domain id of ROS_DOMAIN_ID's value (nullptr or empty: 0). Throws dsc::Error unless it
// is a whole number in 0..232 (the range DDS's port mapping allows).
std::uint32_t domain_id(const char* ros_domain_id);

// A ROS 2 QoS profile, as far as matching goes (durability volatile, history keep last).
struct Qos {
  bool reliable = false;
  std::uint32_t depth = 5;
};
// rclcpp::SensorDataQoS (best effort, keep last 5): what LiDAR drivers publish with by default.
inline Qos sensor_data_qos() { return {false, 5}; }
// rclcpp's default profile (reliable, keep last 10).
inline Qos reliable_qos() { return {true, 10}; }

// A stamp as ROS 2 carries it (builtin_interfaces/msg/Time).
struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  double seconds() const { return double(sec) + 1e-9 * double(nanosec); }
};
// The stamp of `seconds` (rounded to the nanosecond). Throws outside int32 seconds.
Stamp to_stamp(double seconds);

// One DDS domain participant (joins the domain: discovery starts here). The configuration
// (interfaces, discovery peers) comes from CYCLONEDDS_URI as for any Cyclone DDS application.
class Participant {
 public:
  explicit Participant(std::uint32_t domain_id);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  std::uint32_t domain_id() const noexcept { return domain_; }
  std::int32_t handle() const noexcept { return handle_; }

 private:
  std::uint32_t domain_;
  std::int32_t handle_;
};

// A received sensor_msgs/msg/PointCloud2.
struct ReceivedCloud {
  PointCloud cloud;     // finite points, x y z and intensity (0 where the message has none)
  Stamp stamp;          // header.stamp
  std::string frame_id;
  std::size_t width = 0, height = 0;
  std::size_t bytes = 0;  // serialised size
  std::chrono::steady_clock::time_point received;  // when the sample was taken off the reader
};

// Why a publisher on the topic cannot reach us: another type on the topic name, or a QoS that does
// not match ours (a best-effort publisher and a reliable subscription).
struct Mismatch {
  std::string message;
};

// Subscribes to a PointCloud2 topic. A thread takes every sample as it arrives into a queue (no
// cloud is lost to a slow consumer once DDS delivered it; reliable QoS makes DDS deliver them all);
// next() decodes them in order.
class CloudSubscriber {
 public:
  CloudSubscriber(Participant& participant, const std::string& ros_topic, Qos qos);
  ~CloudSubscriber();
  CloudSubscriber(const CloudSubscriber&) = delete;
  CloudSubscriber& operator=(const CloudSubscriber&) = delete;

  // The next cloud, waiting up to timeout_s; nullopt when none came. A malformed message throws
  // dsc::Error naming the topic (the message is consumed: the next call goes on with the next).
  std::optional<ReceivedCloud> next(double timeout_s);

  struct Status {
    std::size_t publishers = 0;     // matched now
    bool had_publisher = false;     // some publisher was matched at some time
    std::size_t received = 0;       // samples taken
    std::size_t queued = 0, max_queued = 0;
    std::size_t lost = 0;           // samples DDS reports lost (best effort)
    std::vector<Mismatch> mismatches;  // publishers on the topic name we cannot read
  };
  Status status() const;
  const std::string& topic() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One verified loop, as published.
struct LoopMessage {
  std::int64_t query_frame = 0, match_frame = 0;
  Stamp query_stamp, match_stamp;
  std::string frame_id;                                // the LiDAR's frame (the clouds' header.frame_id)
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();  // the query scan's pose in the match scan's frame
  Information6 information = Information6::Zero();     // x y z, rotation x y z (ROS's covariance order)
  double distance = 0.0;                               // descriptor distance
  double yaw = 0.0;                                    // radians, the descriptor's estimate (NaN: none)
  double fitness = 0.0, rmse = 0.0;                    // of the registration
};
// The covariance of an information matrix (its inverse, symmetrised); where the information is not
// positive definite, ROS's "unknown" covariance: all zero but -1 at (0, 0).
Information6 covariance_of(const Information6& information);
// geometry_msgs/msg/PoseWithCovarianceStamped's header.frame_id for a loop: "<frame_id>@<sec>.<nanosec,
// 9 digits>", the match scan's frame at the match's stamp (header.stamp is the query's stamp).
std::string loop_pose_frame(const std::string& frame_id, Stamp match_stamp);

// Publishes loops on <prefix>/loop_pose (geometry_msgs/msg/PoseWithCovarianceStamped: header.stamp
// the query's stamp, header.frame_id loop_pose_frame(), the covariance covariance_of(information))
// and <prefix>/loop_closure (dsc_msgs/msg/LoopClosure: every field of LoopMessage), reliable,
// keep last `depth`.
class LoopPublisher {
 public:
  LoopPublisher(Participant& participant, const std::string& ros_prefix, std::uint32_t depth = 100);
  ~LoopPublisher();
  LoopPublisher(const LoopPublisher&) = delete;
  LoopPublisher& operator=(const LoopPublisher&) = delete;
  void publish(const LoopMessage& loop);
  std::size_t subscribers() const;  // matched on <prefix>/loop_closure or <prefix>/loop_pose, at most
  // Waits until every matched reader acknowledged what was published (reliable), up to timeout_s.
  bool wait_for_acks(double timeout_s) const;
  std::string pose_topic() const;
  std::string closure_topic() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A received loop: the dsc_msgs/msg/LoopClosure, or a PoseWithCovarianceStamped decoded back
// (loop_pose: query and match frames -1, information the inverse of its covariance, match stamp
// and frame from header.frame_id).
struct ReceivedLoop {
  LoopMessage loop;
  bool from_pose = false;
  Information6 covariance = Information6::Zero();  // as received
};

// Subscribes to both loop topics of `ros_prefix` (reliable, keep last `depth`), for back ends in
// C++ and for tests.
class LoopSubscriber {
 public:
  LoopSubscriber(Participant& participant, const std::string& ros_prefix, std::uint32_t depth = 100);
  ~LoopSubscriber();
  LoopSubscriber(const LoopSubscriber&) = delete;
  LoopSubscriber& operator=(const LoopSubscriber&) = delete;
  // Every loop received since the last call (both topics, each in its order), waiting up to
  // timeout_s for the first.
  std::vector<ReceivedLoop> take(double timeout_s);
  std::size_t publishers() const;  // matched on <prefix>/loop_closure
  bool had_publisher() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Publishes PointCloud2 as a LiDAR driver does: fields x y z intensity (float32, point_step 16),
// height 1, dense. For replaying recordings into a ROS 2 system and for tests.
class CloudPublisher {
 public:
  CloudPublisher(Participant& participant, const std::string& ros_topic, Qos qos);
  ~CloudPublisher();
  CloudPublisher(const CloudPublisher&) = delete;
  CloudPublisher& operator=(const CloudPublisher&) = delete;
  void publish(const PointCloud& cloud, Stamp stamp, const std::string& frame_id);
  std::size_t subscribers() const;
  // Waits until `n` subscribers are matched, up to timeout_s; whether they are.
  bool wait_for_subscribers(std::size_t n, double timeout_s) const;
  bool wait_for_acks(double timeout_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A stamped pose of nav_msgs: an odometry sample (nav_msgs/msg/Odometry's pose.pose, the pose of
// child_frame_id in header.frame_id), a pose of a path (nav_msgs/msg/Path).
struct TimedPose {
  Stamp stamp;
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
};

// Subscribes to nav_msgs/msg/Odometry; take() returns what arrived since the last call, in order.
class OdometrySubscriber {
 public:
  OdometrySubscriber(Participant& participant, const std::string& ros_topic, Qos qos);
  ~OdometrySubscriber();
  OdometrySubscriber(const OdometrySubscriber&) = delete;
  OdometrySubscriber& operator=(const OdometrySubscriber&) = delete;
  std::vector<TimedPose> take();
  const std::string& frame_id() const noexcept;  // header.frame_id of the last sample ("" before one)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Publishes nav_msgs/msg/Odometry (pose only: zero twist, zero covariances). Replays and tests.
class OdometryPublisher {
 public:
  OdometryPublisher(Participant& participant, const std::string& ros_topic, Qos qos);
  ~OdometryPublisher();
  OdometryPublisher(const OdometryPublisher&) = delete;
  OdometryPublisher& operator=(const OdometryPublisher&) = delete;
  void publish(const TimedPose& pose, const std::string& frame_id, const std::string& child_frame_id);
  std::size_t subscribers() const;
  bool wait_for_acks(double timeout_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Publishes nav_msgs/msg/Path (reliable, keep last 1).
class PathPublisher {
 public:
  PathPublisher(Participant& participant, const std::string& ros_topic);
  ~PathPublisher();
  PathPublisher(const PathPublisher&) = delete;
  PathPublisher& operator=(const PathPublisher&) = delete;
  // header.stamp `stamp`, every pose's header.frame_id and the path's `frame_id`.
  void publish(Stamp stamp, const std::string& frame_id, const std::vector<TimedPose>& poses);
  bool wait_for_acks(double timeout_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Subscribes to nav_msgs/msg/Path (reliable, keep last 1); take() returns the newest path received
// since the last call.
class PathSubscriber {
 public:
  PathSubscriber(Participant& participant, const std::string& ros_topic);
  ~PathSubscriber();
  PathSubscriber(const PathSubscriber&) = delete;
  PathSubscriber& operator=(const PathSubscriber&) = delete;
  std::optional<std::vector<TimedPose>> take();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dsc::ros2
