// The other ROS 2 nodes of tests/ros2/ros2_loopback.sh, over dsc_ros2:
//   ros2_peer play DIR TOPIC [--best-effort] [--hz HZ] [--wait-subscribers N] [--odometry TUM ODOM_TOPIC]
//       a LiDAR driver: every scan of the recording DIR (any dsc input) as a PointCloud2 stamped
//       with the recording's time (10 Hz from 0 where it has none), at HZ (0: as fast as the
//       subscribers acknowledge), after N subscribers matched; then waits for every acknowledgement.
//       --odometry: before each scan, pose i of the TUM file as nav_msgs/msg/Odometry, same stamp.
//   ros2_peer listen PREFIX OUT.csv SECONDS [PATH.tum]
//       a back end: every loop of PREFIX/loop_closure and PREFIX/loop_pose written to OUT.csv
//       (%.17g) until the loop publisher left (exit 0) or SECONDS passed (exit 3); the last
//       PREFIX/path (nav_msgs/msg/Path) to PATH.tum.
//   ros2_peer publish-loops PREFIX SECONDS
//       a publisher of PoseWithCovarianceStamped on PREFIX/loop_pose for SECONDS (another type).
// The domain is ROS_DOMAIN_ID's, the network CYCLONEDDS_URI's.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include <Eigen/Geometry>

#include "dsc/error.hpp"
#include "dsc/pose_graph.hpp"
#include "dsc/ros2.hpp"
#include "dsc/sources.hpp"

namespace {

namespace r2 = dsc::ros2;
using Clock = std::chrono::steady_clock;

int play(int argc, char** argv) {
  if (argc < 4) return 2;
  r2::Qos qos = r2::reliable_qos();
  double hz = 10.0;
  std::size_t wait = 1;
  std::string odometry_file, odometry_topic;
  for (int i = 4; i < argc; ++i) {
    const std::string o = argv[i];
    if (o == "--best-effort") qos = r2::sensor_data_qos();
    else if (o == "--hz" && i + 1 < argc) hz = std::atof(argv[++i]);
    else if (o == "--wait-subscribers" && i + 1 < argc) wait = std::strtoul(argv[++i], nullptr, 10);
    else if (o == "--odometry" && i + 2 < argc) {
      odometry_file = argv[++i];
      odometry_topic = argv[++i];
    } else return 2;
  }
  const auto in = dsc::sources::open_input(argv[2]);
  const dsc::FrameSource& src = *in.source;
  // A reliable replay keeps every cloud in its history until the subscriber has it: with keep
  // last 10, a subscriber slowed by a loaded machine loses the clouds its repairs (megabytes a
  // cloud, over small socket buffers) did not fetch within ten clouds, and the comparison with
  // dsc loop needs every one.
  if (qos.reliable) qos.depth = std::max<std::uint32_t>(qos.depth, static_cast<std::uint32_t>(src.size()));
  r2::Participant dds(r2::domain_id(std::getenv("ROS_DOMAIN_ID")));
  r2::CloudPublisher pub(dds, argv[3], qos);
  std::optional<r2::OdometryPublisher> odom;
  dsc::TimedPoses odometry;
  if (!odometry_file.empty()) {
    odometry = dsc::read_tum(odometry_file);
    if (odometry.poses.size() < src.size()) throw dsc::Error(odometry_file + ": fewer poses than scans");
    odom.emplace(dds, odometry_topic, qos);
  }
  if (wait && !pub.wait_for_subscribers(wait, 60.0)) {
    std::fprintf(stderr, "ros2_peer: no subscriber of %s within 60 s\n", argv[3]);
    return 3;
  }
  for (int k = 0; odom && wait && odom->subscribers() < wait; ++k) {
    if (k == 6000) {
      std::fprintf(stderr, "ros2_peer: no subscriber of %s within 60 s\n", odometry_topic.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const bool times = src.trajectory().times.size() >= src.size();
  const auto start = Clock::now();
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double t = times ? src.time(i) : 0.1 * double(i);
    if (hz > 0) std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(double(i) / hz)));
    if (odom) odom->publish({r2::to_stamp(t), odometry.poses[i]}, "odom", "velodyne");
    pub.publish(src.frame(i), r2::to_stamp(t), "velodyne");
    if (hz <= 0) pub.wait_for_acks(10.0);
  }
  const bool acked = pub.wait_for_acks(60.0) && (!odom || odom->wait_for_acks(60.0));
  std::fprintf(stderr, "ros2_peer: published %zu clouds on %s in %.2f s%s\n", src.size(), argv[3],
               std::chrono::duration<double>(Clock::now() - start).count(), acked ? "" : " (not all acknowledged)");
  return acked ? 0 : 3;
}

int listen(int argc, char** argv) {
  if (argc < 5) return 2;
  r2::Participant dds(r2::domain_id(std::getenv("ROS_DOMAIN_ID")));
  r2::LoopSubscriber sub(dds, argv[2]);
  r2::PathSubscriber paths(dds, std::string(argv[2]) + "/path");
  std::optional<std::vector<r2::TimedPose>> path;
  const double limit = std::atof(argv[4]);
  std::ofstream out(argv[3]);
  out << "topic,query_frame,match_frame,query_sec,query_nanosec,match_sec,match_nanosec,frame_id,x,y,z,qx,qy,qz,qw,"
         "distance,yaw,fitness,rmse,i00..i55,c00..c55\n";
  std::size_t n = 0;
  auto write = [&](const std::vector<r2::ReceivedLoop>& loops) {
    for (const r2::ReceivedLoop& r : loops) {
      const r2::LoopMessage& l = r.loop;
      const Eigen::Matrix4d& T = l.pose;
      const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
      char buf[64];
      out << (r.from_pose ? "loop_pose" : "loop_closure") << ',' << l.query_frame << ',' << l.match_frame << ','
          << l.query_stamp.sec << ',' << l.query_stamp.nanosec << ',' << l.match_stamp.sec << ','
          << l.match_stamp.nanosec << ',' << l.frame_id;
      for (double v : {T(0, 3), T(1, 3), T(2, 3), q.x(), q.y(), q.z(), q.w(), l.distance, l.yaw, l.fitness, l.rmse}) {
        std::snprintf(buf, sizeof buf, ",%.17g", v);
        out << buf;
      }
      for (const dsc::Information6* m : {&l.information, &r.covariance})
        for (int i = 0; i < 6; ++i)
          for (int j = i; j < 6; ++j) {
            std::snprintf(buf, sizeof buf, ",%.17g", (*m)(i, j));
            out << buf;
          }
      out << '\n';
      ++n;
    }
    out.flush();
  };
  auto keep_path = [&] {
    if (auto p = paths.take()) path = std::move(p);
    if (!path || argc < 6) return;
    dsc::TimedPoses t;
    for (const auto& p : *path) {
      t.times.push_back(p.stamp.seconds());
      t.poses.push_back(p.pose);
    }
    dsc::write_tum(argv[5], t);
  };
  const auto start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - start).count() < limit) {
    write(sub.take(0.2));
    if (sub.had_publisher() && sub.publishers() == 0) {
      write(sub.take(0.0));  // what came before the publisher left
      keep_path();
      std::fprintf(stderr, "ros2_peer: %zu loop messages; the publisher left\n", n);
      return 0;
    }
  }
  std::fprintf(stderr, "ros2_peer: %zu loop messages; no end within %.0f s\n", n, limit);
  return 3;
}

int publish_loops(int argc, char** argv) {
  if (argc < 4) return 2;
  r2::Participant dds(r2::domain_id(std::getenv("ROS_DOMAIN_ID")));
  r2::LoopPublisher pub(dds, argv[2]);
  const double secs = std::atof(argv[3]);
  const auto start = Clock::now();
  r2::LoopMessage m;
  m.information = dsc::Information6::Identity();
  while (std::chrono::duration<double>(Clock::now() - start).count() < secs) {
    pub.publish(m);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "play") return play(argc, argv);
    if (mode == "listen") return listen(argc, argv);
    if (mode == "publish-loops") return publish_loops(argc, argv);
    std::fprintf(stderr, "usage: ros2_peer play|listen|publish-loops ...\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ros2_peer: %s\n", e.what());
    return 2;
  }
}
