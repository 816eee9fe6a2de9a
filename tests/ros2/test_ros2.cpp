// dsc_ros2 in one process over loopback DDS (CYCLONEDDS_URI: tests/ros2/cyclonedds-lo.xml, set by
// ctest): names, stamps and covariances; a PointCloud2 round trip through Cyclone's serialiser and
// the bag readers' CDR decoder; loops through both loop topics; the mismatch messages.
// (Malformed PointCloud2 bytes are the bag decoder's, tested with the sources.)
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/ros2.hpp"

namespace {

namespace r2 = dsc::ros2;

// A domain of its own per test process (tests run in parallel), and topics of its own should two
// processes share one.
std::uint32_t test_domain() { return 120 + static_cast<std::uint32_t>(::getpid() % 100); }
std::string ns(const std::string& name) { return "/test" + std::to_string(::getpid()) + "/" + name; }

TEST(Ros2Names, TopicsAndDomains) {
  EXPECT_EQ(r2::dds_topic("/points"), "rt/points");
  EXPECT_EQ(r2::dds_topic("velodyne/points"), "rt/velodyne/points");
  EXPECT_EQ(r2::dds_topic("/dsc/loop_pose"), "rt/dsc/loop_pose");
  for (const char* bad : {"", "/", "a//b", "/1points", "a b", "points/", "p-q"}) EXPECT_THROW(r2::dds_topic(bad), dsc::Error) << bad;
  EXPECT_EQ(r2::domain_id(nullptr), 0u);
  EXPECT_EQ(r2::domain_id(""), 0u);
  EXPECT_EQ(r2::domain_id("42"), 42u);
  EXPECT_EQ(r2::domain_id("232"), 232u);
  for (const char* bad : {"233", "-1", "x", "1.5", "00001"}) EXPECT_THROW(r2::domain_id(bad), dsc::Error) << bad;
  EXPECT_STREQ(r2::kPointCloud2Type, "sensor_msgs::msg::dds_::PointCloud2_");
}

TEST(Ros2Names, StampsAndLoopFrames) {
  const r2::Stamp s = r2::to_stamp(1317376844.123456789);
  EXPECT_EQ(s.sec, 1317376844);
  EXPECT_NEAR(double(s.nanosec), 123456789.0, 300.0);  // the double holds ~0.24 us at this magnitude
  const r2::Stamp z = r2::to_stamp(0.9999999999);
  EXPECT_EQ(z.sec, 1);
  EXPECT_EQ(z.nanosec, 0u);
  EXPECT_EQ(r2::to_stamp(0.10381).nanosec, 103810000u);
  EXPECT_THROW(r2::to_stamp(3e9), dsc::Error);
  EXPECT_EQ(r2::loop_pose_frame("velodyne", {12, 3400}), "velodyne@12.000003400");
}

TEST(Ros2Names, CovarianceIsTheInverseOfTheInformation) {
  r2::LoopMessage m;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
  const dsc::Information6 info = A * A.transpose() + 6.0 * dsc::Information6::Identity();
  const dsc::Information6 cov = r2::covariance_of(info);
  EXPECT_LT((cov * info - dsc::Information6::Identity()).norm(), 1e-12);
  EXPECT_EQ(cov, cov.transpose());
  const dsc::Information6 unknown = r2::covariance_of(dsc::Information6::Zero());
  EXPECT_EQ(unknown(0, 0), -1.0);
  EXPECT_EQ(unknown.cwiseAbs().sum(), 1.0);
}

class Ros2Loopback : public ::testing::Test {
 protected:
  r2::Participant dds{test_domain()};
};

// What `sub` reports of publishers it cannot read, once discovery told it (bounded wait).
std::vector<r2::Mismatch> mismatches_of(r2::CloudSubscriber& sub) {
  std::vector<r2::Mismatch> mm;
  for (int k = 0; k < 300 && mm.empty(); ++k) {
    sub.next(0.1);
    mm = sub.status().mismatches;
  }
  return mm;
}

TEST_F(Ros2Loopback, PointCloudRoundTripIsExact) {
  r2::CloudSubscriber sub(dds, ns("points"), r2::reliable_qos());
  r2::CloudPublisher pub(dds, ns("points"), r2::reliable_qos());
  ASSERT_TRUE(pub.wait_for_subscribers(1, 30.0));
  dsc::PointCloud cloud;
  for (int i = 0; i < 50000; ++i)
    cloud.points.push_back({float(i) * 0.001f, -float(i) * 0.5f, std::sin(float(i)), float(i % 256)});
  pub.publish(cloud, {1317376844, 123000000}, "velodyne");
  dsc::PointCloud second;
  second.points.push_back({1.f, 2.f, 3.f, 4.f});
  pub.publish(second, {1317376844, 223000000}, "velodyne");
  std::optional<r2::ReceivedCloud> got;
  for (int k = 0; k < 300 && !got; ++k) got = sub.next(0.1);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->stamp.sec, 1317376844);
  EXPECT_EQ(got->stamp.nanosec, 123000000u);
  EXPECT_EQ(got->frame_id, "velodyne");
  EXPECT_EQ(got->width, 50000u);
  EXPECT_EQ(got->height, 1u);
  ASSERT_EQ(got->cloud.points.size(), cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    ASSERT_EQ(got->cloud.points[i].x, cloud.points[i].x) << i;
    ASSERT_EQ(got->cloud.points[i].y, cloud.points[i].y) << i;
    ASSERT_EQ(got->cloud.points[i].z, cloud.points[i].z) << i;
    ASSERT_EQ(got->cloud.points[i].intensity, cloud.points[i].intensity) << i;
  }
  std::optional<r2::ReceivedCloud> next;
  for (int k = 0; k < 300 && !next; ++k) next = sub.next(0.1);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->stamp.nanosec, 223000000u);
  ASSERT_EQ(next->cloud.points.size(), 1u);
  EXPECT_EQ(next->cloud.points[0].intensity, 4.f);
  const auto st = sub.status();
  EXPECT_EQ(st.received, 2u);
  EXPECT_EQ(st.publishers, 1u);
  EXPECT_TRUE(st.had_publisher);
  EXPECT_TRUE(st.mismatches.empty());
}

TEST_F(Ros2Loopback, LoopsArriveOnBothTopics) {
  r2::LoopSubscriber sub(dds, ns("dsc"));
  r2::LoopPublisher pub(dds, ns("dsc"));
  for (int k = 0; k < 300 && pub.subscribers() == 0; ++k) usleep(10000);
  ASSERT_EQ(pub.subscribers(), 1u);
  r2::LoopMessage m;
  m.query_frame = 4500;
  m.match_frame = 3;
  m.query_stamp = {450, 1000};
  m.match_stamp = {0, 310000000};
  m.frame_id = "velodyne";
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.1, 0.2, 1.0).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(1.5, -0.25, 0.125);
  m.pose = T;
  Eigen::Matrix<double, 6, 6> A;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) A(r, c) = 0.1 * r - 0.05 * c + (r == c ? 3.0 : 0.0);
  m.information = A * A.transpose();
  m.distance = 0.25;
  m.yaw = -0.5;
  m.fitness = 0.93;
  m.rmse = 0.12;
  pub.publish(m);
  std::vector<r2::ReceivedLoop> got;
  for (int k = 0; k < 300 && got.size() < 2; ++k) {
    auto more = sub.take(0.1);
    got.insert(got.end(), more.begin(), more.end());
  }
  ASSERT_EQ(got.size(), 2u);
  const r2::ReceivedLoop& full = got[0].from_pose ? got[1] : got[0];
  const r2::ReceivedLoop& pose = got[0].from_pose ? got[0] : got[1];
  ASSERT_FALSE(full.from_pose);
  ASSERT_TRUE(pose.from_pose);
  EXPECT_EQ(full.loop.query_frame, 4500);
  EXPECT_EQ(full.loop.match_frame, 3);
  EXPECT_EQ(full.loop.query_stamp.sec, 450);
  EXPECT_EQ(full.loop.query_stamp.nanosec, 1000u);
  EXPECT_EQ(full.loop.match_stamp.nanosec, 310000000u);
  EXPECT_EQ(full.loop.frame_id, "velodyne");
  EXPECT_EQ(full.loop.information, m.information);  // exact: the doubles themselves
  EXPECT_EQ(full.covariance, r2::covariance_of(m.information));
  EXPECT_LT((full.loop.pose - T).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(full.loop.distance, 0.25);
  EXPECT_EQ(full.loop.yaw, -0.5);
  EXPECT_EQ(full.loop.fitness, 0.93);
  EXPECT_EQ(full.loop.rmse, 0.12);
  // The standard message: the same pose, the match's stamp and frame from header.frame_id, the
  // covariance whose inverse is the information.
  EXPECT_EQ(pose.loop.query_stamp.sec, 450);
  EXPECT_EQ(pose.loop.match_stamp.sec, 0);
  EXPECT_EQ(pose.loop.match_stamp.nanosec, 310000000u);
  EXPECT_EQ(pose.loop.frame_id, "velodyne");
  EXPECT_LT((pose.loop.pose - T).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(pose.covariance, full.covariance);
  EXPECT_LT((pose.loop.information - m.information).norm() / m.information.norm(), 1e-12);
}

TEST_F(Ros2Loopback, AnotherTypeOnTheTopicIsNamed) {
  // A PoseWithCovarianceStamped publisher on /test/wrong/loop_pose, read as a point cloud topic.
  r2::LoopPublisher wrong(dds, ns("wrong"));
  r2::CloudSubscriber sub(dds, ns("wrong/loop_pose"), r2::sensor_data_qos());
  const std::vector<r2::Mismatch> mm = mismatches_of(sub);
  ASSERT_EQ(mm.size(), 1u);
  EXPECT_NE(mm[0].message.find("geometry_msgs::msg::dds_::PoseWithCovarianceStamped_"), std::string::npos) << mm[0].message;
  EXPECT_NE(mm[0].message.find("not sensor_msgs::msg::dds_::PointCloud2_"), std::string::npos) << mm[0].message;
  EXPECT_EQ(sub.status().publishers, 0u);
}

TEST_F(Ros2Loopback, BestEffortPublisherAndReliableSubscriptionDoNotMatch) {
  r2::CloudPublisher pub(dds, ns("be"), r2::sensor_data_qos());
  r2::CloudSubscriber sub(dds, ns("be"), r2::reliable_qos());
  const std::vector<r2::Mismatch> mm = mismatches_of(sub);
  ASSERT_EQ(mm.size(), 1u);
  EXPECT_NE(mm[0].message.find("best effort"), std::string::npos) << mm[0].message;
  EXPECT_EQ(sub.status().publishers, 0u);
  // The other way round matches: a reliable publisher serves a best-effort subscription.
  r2::CloudPublisher reliable(dds, ns("be2"), r2::reliable_qos());
  r2::CloudSubscriber best_effort(dds, ns("be2"), r2::sensor_data_qos());
  EXPECT_TRUE(reliable.wait_for_subscribers(1, 30.0));
}

TEST_F(Ros2Loopback, EmptyCloudArrivesEmpty) {
  r2::CloudSubscriber sub(dds, ns("empty"), r2::reliable_qos());
  r2::CloudPublisher pub(dds, ns("empty"), r2::reliable_qos());
  ASSERT_TRUE(pub.wait_for_subscribers(1, 30.0));
  pub.publish(dsc::PointCloud{}, {1, 0}, "velodyne");  // a valid, empty cloud
  std::optional<r2::ReceivedCloud> got;
  for (int k = 0; k < 300 && !got; ++k) got = sub.next(0.1);
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->cloud.points.empty());
}

}  // namespace

namespace {

TEST_F(Ros2Loopback, OdometryAndPathRoundTrip) {
  r2::OdometrySubscriber odom_in(dds, ns("odom"), r2::reliable_qos());
  r2::OdometryPublisher odom_out(dds, ns("odom"), r2::reliable_qos());
  r2::PathSubscriber path_in(dds, ns("path"));
  r2::PathPublisher path_out(dds, ns("path"));
  for (int k = 0; k < 300 && odom_out.subscribers() == 0; ++k) usleep(10000);
  ASSERT_EQ(odom_out.subscribers(), 1u);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(10.5, -3.25, 0.5);
  odom_out.publish({{7, 5}, T}, "odom", "velodyne");
  odom_out.publish({{8, 6}, Eigen::Matrix4d::Identity()}, "odom", "velodyne");
  std::vector<r2::TimedPose> got;
  for (int k = 0; k < 300 && got.size() < 2; ++k) {
    for (const auto& p : odom_in.take()) got.push_back(p);
    usleep(10000);
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].stamp.sec, 7);
  EXPECT_EQ(got[0].stamp.nanosec, 5u);
  EXPECT_LT((got[0].pose - T).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(got[1].stamp.sec, 8);
  EXPECT_EQ(odom_in.frame_id(), "odom");

  for (int k = 0; k < 300; ++k) {
    path_out.publish({9, 0}, "odom", got);
    std::optional<std::vector<r2::TimedPose>> path;
    for (int j = 0; j < 10 && !path; ++j) {
      usleep(10000);
      path = path_in.take();
    }
    if (!path) continue;
    ASSERT_EQ(path->size(), 2u);
    EXPECT_EQ((*path)[0].stamp.nanosec, 5u);
    EXPECT_LT(((*path)[0].pose - T).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ((*path)[1].stamp.sec, 8);
    return;
  }
  FAIL() << "no path received";
}

}  // namespace

// Clouds as other drivers lay them out, written with Cyclone's own C types (not CloudPublisher):
// float64 coordinates, a uint8 intensity, padding, two rows with a row gap, big-endian data; and
// one without an x field, refused with a message naming the topic.
extern "C" {
#include "dds/dds.h"
#include "ros2_messages.h"
}

namespace {

void put_be(std::vector<std::uint8_t>& data, std::size_t at, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  for (int b = 0; b < 8; ++b) data[at + std::size_t(b)] = static_cast<std::uint8_t>(u >> (56 - 8 * b));
}

TEST_F(Ros2Loopback, OtherLayoutsDecodeAndAMissingFieldIsNamed) {
  const std::string topic = ns("layouts");
  r2::CloudSubscriber sub(dds, topic, r2::reliable_qos());
  const dds_entity_t t = dds_create_topic(dds.handle(), &sensor_msgs_msg_dds__PointCloud2__desc,
                                          r2::dds_topic(topic).c_str(), nullptr, nullptr);
  ASSERT_GT(t, 0);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  const dds_entity_t w = dds_create_writer(dds.handle(), t, q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(w, 0);
  for (int k = 0; k < 300; ++k) {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(w, &st);
    if (st.current_count > 0) break;
    usleep(10000);
  }
  // 2 rows x 3 points, point_step 32 (x y z float64 at 0 8 16, intensity uint8 at 24), rows 100
  // bytes apart, big-endian.
  char nx[] = "x", ny[] = "y", nz[] = "z", ni[] = "intensity";
  sensor_msgs_msg_dds__PointField_ fields[4] = {{nx, 0, 8, 1}, {ny, 8, 8, 1}, {nz, 16, 8, 1}, {ni, 24, 2, 1}};
  std::vector<std::uint8_t> data(100 + 3 * 32, 0);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) {
      const std::size_t at = std::size_t(100 * r + 32 * c);
      put_be(data, at, 1.5 * (3 * r + c));
      put_be(data, at + 8, -0.25 * c);
      put_be(data, at + 16, 100.0 + r);
      data[at + 24] = static_cast<std::uint8_t>(10 * (3 * r + c));
    }
  char frame[] = "os_sensor";
  sensor_msgs_msg_dds__PointCloud2_ m{};
  m.header_.stamp_ = {42, 7};
  m.header_.frame_id_ = frame;
  m.height_ = 2;
  m.width_ = 3;
  m.fields_ = {4, 4, fields, false};
  m.is_bigendian_ = true;
  m.point_step_ = 32;
  m.row_step_ = 100;
  m.data_ = {std::uint32_t(data.size()), std::uint32_t(data.size()), data.data(), false};
  ASSERT_EQ(dds_write(w, &m), DDS_RETCODE_OK);
  // The same without x: the decoder's message, naming the topic.
  char nw[] = "w";
  fields[0].name_ = nw;
  ASSERT_EQ(dds_write(w, &m), DDS_RETCODE_OK);

  std::optional<r2::ReceivedCloud> got;
  for (int k = 0; k < 300 && !got; ++k) got = sub.next(0.1);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->frame_id, "os_sensor");
  EXPECT_EQ(got->stamp.sec, 42);
  EXPECT_EQ(got->stamp.nanosec, 7u);
  ASSERT_EQ(got->cloud.points.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(got->cloud.points[std::size_t(i)].x, float(1.5 * i));
    EXPECT_EQ(got->cloud.points[std::size_t(i)].y, float(-0.25 * (i % 3)));
    EXPECT_EQ(got->cloud.points[std::size_t(i)].z, float(100 + i / 3));
    EXPECT_EQ(got->cloud.points[std::size_t(i)].intensity, float(10 * i));
  }
  bool refused = false;
  for (int k = 0; k < 300 && !refused; ++k) {
    try {
      sub.next(0.1);
    } catch (const dsc::Error& e) {
      refused = true;
      EXPECT_NE(std::string(e.what()).find("ros2 topic " + topic + ": PointCloud2 has no x field (fields: w y z intensity)"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_TRUE(refused);
  dds_delete(w);
  dds_delete(t);
}

}  // namespace
