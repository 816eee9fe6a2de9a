// dsc_ros2: ROS 2 topics over Cyclone DDS's C API (dsc/ros2.hpp). The types come from
// idl/ros2_messages.idl (idlc, compiled as C); received point clouds are taken as their
// serialised bytes and decoded by the bag readers' CDR decoder.
#include "dsc/ros2.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "dds/dds.h"
#include "dds/ddsi/ddsi_serdata.h"
#include "dsc/error.hpp"
#include "dsc/sources/parse.hpp"
#include "ros2_messages.h"

namespace dsc::ros2 {

const char* const kPointCloud2Type = "sensor_msgs::msg::dds_::PointCloud2_";
const char* const kPoseWithCovarianceStampedType = "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_";
const char* const kLoopClosureType = "dsc_msgs::msg::dds_::LoopClosure_";

namespace {

// A Cyclone entity (participant, topic, reader, writer, waitset, condition), deleted with its children.
struct Entity {
  dds_entity_t h = 0;
  Entity() = default;
  explicit Entity(dds_entity_t e) : h(e) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& o) noexcept : h(o.h) { o.h = 0; }
  Entity& operator=(Entity&& o) noexcept {
    std::swap(h, o.h);
    return *this;
  }
  ~Entity() {
    if (h > 0) dds_delete(h);
  }
};

dds_entity_t check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw Error("ros2: " + what + ": " + dds_strretcode(-e));
  return e;
}

dds_duration_t duration(double seconds) {
  if (!(seconds > 0)) return 0;
  return seconds > 1e6 ? DDS_INFINITY : static_cast<dds_duration_t>(seconds * 1e9);
}

struct QosHandle {
  dds_qos_t* q;
  explicit QosHandle(Qos qos) : q(dds_create_qos()) {
    dds_qset_reliability(q, qos.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(100));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(std::max<std::uint32_t>(1, qos.depth)));
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  }
  ~QosHandle() { dds_delete_qos(q); }
  QosHandle(const QosHandle&) = delete;
  QosHandle& operator=(const QosHandle&) = delete;
};

dds_entity_t make_topic(Participant& p, const dds_topic_descriptor_t* desc, const std::string& ros_topic) {
  const std::string name = dds_topic(ros_topic);
  return check(dds_create_topic(p.handle(), desc, name.c_str(), nullptr, nullptr),
               "cannot create topic " + name + " of type " + desc->m_typename);
}

// The writer's type: one writer on one topic.
struct Writer {
  Entity topic, writer;
  Writer(Participant& p, const dds_topic_descriptor_t* desc, const std::string& ros_topic, Qos qos)
      : topic(make_topic(p, desc, ros_topic)) {
    const QosHandle q(qos);
    writer = Entity(check(dds_create_writer(p.handle(), topic.h, q.q, nullptr), "cannot create a writer on " + ros_topic));
  }
  std::size_t matched() const {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(writer.h, &st);
    return st.current_count;
  }
  bool acked(double timeout_s) const { return dds_wait_for_acks(writer.h, duration(timeout_s)) == DDS_RETCODE_OK; }
  void write(const void* sample, const std::string& what) const {
    const dds_return_t rc = dds_write(writer.h, sample);
    if (rc != DDS_RETCODE_OK) throw Error("ros2: writing " + what + " failed: " + dds_strretcode(-rc));
  }
};

void set_time(builtin_interfaces_msg_dds__Time_& t, Stamp s) {
  t.sec_ = s.sec;
  t.nanosec_ = s.nanosec;
}
Stamp get_time(const builtin_interfaces_msg_dds__Time_& t) { return {t.sec_, t.nanosec_}; }

void set_pose(geometry_msgs_msg_dds__Pose_& p, const Eigen::Matrix4d& T) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  p.position_ = {T(0, 3), T(1, 3), T(2, 3)};
  p.orientation_ = {q.x(), q.y(), q.z(), q.w()};
}
Eigen::Matrix4d get_pose(const geometry_msgs_msg_dds__Pose_& p) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const auto& o = p.orientation_;
  T.topLeftCorner<3, 3>() = Eigen::Quaterniond(o.w_, o.x_, o.y_, o.z_).normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(p.position_.x_, p.position_.y_, p.position_.z_);
  return T;
}
void set_matrix(double (&out)[36], const Information6& m) {
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) out[6 * r + c] = m(r, c);
}
Information6 get_matrix(const double (&in)[36]) {
  Information6 m;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) m(r, c) = in[6 * r + c];
  return m;
}

const char* policy_name(dds_qos_policy_id_t id) {
  switch (id) {
    case DDS_RELIABILITY_QOS_POLICY_ID: return "reliability";
    case DDS_DURABILITY_QOS_POLICY_ID: return "durability";
    case DDS_DEADLINE_QOS_POLICY_ID: return "deadline";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "liveliness";
    case DDS_OWNERSHIP_QOS_POLICY_ID: return "ownership";
    case DDS_PRESENTATION_QOS_POLICY_ID: return "presentation";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID: return "destination order";
    default: return "a QoS policy";
  }
}

}  // namespace

std::string dds_topic(const std::string& ros_topic) {
  std::string t = ros_topic;
  if (!t.empty() && t[0] == '/') t.erase(0, 1);
  bool ok = !t.empty() && t.back() != '/';
  bool segment_start = true;
  for (char ch : t) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '/') {
      if (segment_start) ok = false;  // "//"
      segment_start = true;
      continue;
    }
    if (!(std::isalnum(c) || ch == '_') || (segment_start && std::isdigit(c))) ok = false;
    segment_start = false;
  }
  if (!ok)
    throw Error("ros2: '" + ros_topic + "' is not a ROS 2 topic name (letters, digits, '_' and '/'; no segment "
                "starting with a digit)");
  return "rt/" + t;
}

std::uint32_t domain_id(const char* text) {
  if (!text || !*text) return 0;
  const std::string s(text);
  const bool digits = s.size() <= 3 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || std::stoul(s) > 232)
    throw Error("ros2: ROS_DOMAIN_ID='" + s + "' is not a domain id (a whole number in 0..232)");
  return static_cast<std::uint32_t>(std::stoul(s));
}

Stamp to_stamp(double seconds) {
  if (!(std::fabs(seconds) < 2147483647.0))
    throw Error("ros2: time " + std::to_string(seconds) + " s does not fit a ROS 2 stamp");
  double sec = std::floor(seconds);
  auto ns = static_cast<std::int64_t>(std::llround((seconds - sec) * 1e9));
  if (ns >= 1000000000) {
    sec += 1;
    ns -= 1000000000;
  }
  return {static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(ns)};
}

Participant::Participant(std::uint32_t domain) : domain_(domain) {
  handle_ = dds_create_participant(domain, nullptr, nullptr);
  if (handle_ < 0)
    throw Error("ros2: cannot join DDS domain " + std::to_string(domain) + ": " + dds_strretcode(-handle_) +
                " (check CYCLONEDDS_URI)");
}
Participant::~Participant() { dds_delete(handle_); }

// ---- point clouds in ---------------------------------------------------------------------------

struct CloudSubscriber::Impl {
  std::string ros_topic, dds_name;
  Qos qos;
  Entity topic, reader, publications, waitset, readcond, guard;
  std::thread thread;
  mutable std::mutex mu;
  std::condition_variable cv;
  struct Raw {
    std::string bytes;
    std::chrono::steady_clock::time_point received;
  };
  std::deque<Raw> queue;
  Status st;
  std::string failure;  // the receiving thread's error, rethrown by next()
  bool stop = false;

  // Every sample the reader holds, as bytes.
  std::vector<Raw> take_all() {
    constexpr uint32_t kMax = 16;
    std::vector<Raw> got;
    for (;;) {
      ddsi_serdata* sd[kMax];
      dds_sample_info_t info[kMax];
      const dds_return_t n = dds_takecdr(reader.h, sd, kMax, info, DDS_ANY_STATE);
      if (n <= 0) return got;
      const auto now = std::chrono::steady_clock::now();
      for (dds_return_t i = 0; i < n; ++i) {
        if (info[i].valid_data) {
          Raw r;
          r.bytes.resize(ddsi_serdata_size(sd[i]));
          ddsi_serdata_to_ser(sd[i], 0, r.bytes.size(), r.bytes.data());
          r.received = now;
          got.push_back(std::move(r));
        }
        ddsi_serdata_unref(sd[i]);
      }
    }
  }

  // Publications on our topic name that we cannot read: another type, or best effort where we ask
  // for reliable (DDS matches neither; discovery still tells us of them).
  std::vector<Mismatch> scan_publications() const {
    std::vector<Mismatch> out;
    constexpr uint32_t kMax = 64;
    void* samples[kMax] = {nullptr};
    dds_sample_info_t info[kMax];
    const dds_return_t n = dds_read(publications.h, samples, info, kMax, kMax);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!info[i].valid_data || info[i].instance_state != DDS_IST_ALIVE) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (!e->topic_name || dds_name != e->topic_name) continue;
      const std::string type = e->type_name ? e->type_name : "?";
      if (type != kPointCloud2Type) {
        out.push_back({"a publisher on " + ros_topic + " (" + dds_name + ") sends " + type + ", not " +
                       kPointCloud2Type + " (sensor_msgs/msg/PointCloud2)"});
        continue;
      }
      dds_reliability_kind_t kind = DDS_RELIABILITY_BEST_EFFORT;
      dds_duration_t blocking = 0;
      if (qos.reliable && e->qos && dds_qget_reliability(e->qos, &kind, &blocking) &&
          kind == DDS_RELIABILITY_BEST_EFFORT)
        out.push_back({"a publisher on " + ros_topic + " sends best effort and this subscription asks for reliable "
                       "delivery: the two do not match (subscribe best effort, or publish reliable)"});
    }
    if (n > 0) dds_return_loan(publications.h, samples, n);
    return out;
  }

  // The matched publishers are read before the samples are taken, and both published together:
  // "no publisher and nothing queued" then means every sample sent before the last publisher left
  // has been taken (DDS delivers a writer's samples before it unmatches).
  void update() {
    dds_subscription_matched_status_t m{};
    dds_get_subscription_matched_status(reader.h, &m);
    std::vector<Raw> got = take_all();
    {
      std::lock_guard<std::mutex> lock(mu);
      for (auto& r : got) queue.push_back(std::move(r));
      st.received += got.size();
      st.max_queued = std::max(st.max_queued, queue.size());
      st.publishers = m.current_count;
      st.had_publisher = st.had_publisher || m.total_count > 0 || !got.empty();
      cv.notify_all();
    }
    dds_sample_lost_status_t lost{};
    dds_get_sample_lost_status(reader.h, &lost);
    dds_requested_incompatible_qos_status_t inc{};
    dds_get_requested_incompatible_qos_status(reader.h, &inc);
    std::vector<Mismatch> mm = scan_publications();
    if (inc.total_count > 0 && mm.empty())
      mm.push_back({"a publisher on " + ros_topic + " offers QoS that does not match this subscription (" +
                    policy_name(static_cast<dds_qos_policy_id_t>(inc.last_policy_id)) + ")"});
    std::lock_guard<std::mutex> lock(mu);
    st.lost = lost.total_count;
    st.mismatches = std::move(mm);
  }

  void run() {
    try {
      while (true) {
        {
          std::lock_guard<std::mutex> lock(mu);
          if (stop) return;
        }
        dds_attach_t xs[4];
        dds_waitset_wait(waitset.h, xs, 4, DDS_MSECS(100));
        update();
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mu);
      failure = e.what();
      cv.notify_all();
    }
  }
};

CloudSubscriber::CloudSubscriber(Participant& p, const std::string& ros_topic, Qos qos) : impl_(new Impl) {
  Impl& m = *impl_;
  m.ros_topic = ros_topic;
  m.dds_name = dds_topic(ros_topic);
  m.qos = qos;
  m.topic = Entity(make_topic(p, &sensor_msgs_msg_dds__PointCloud2__desc, ros_topic));
  const QosHandle q(qos);
  m.reader = Entity(check(dds_create_reader(p.handle(), m.topic.h, q.q, nullptr), "cannot subscribe to " + ros_topic));
  m.publications = Entity(check(dds_create_reader(p.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                                "cannot read DDS discovery (DCPSPublication)"));
  m.waitset = Entity(check(dds_create_waitset(p.handle()), "cannot create a waitset"));
  m.readcond = Entity(check(dds_create_readcondition(m.reader.h, DDS_ANY_STATE), "cannot create a read condition"));
  m.guard = Entity(check(dds_create_guardcondition(p.handle()), "cannot create a guard condition"));
  check(dds_waitset_attach(m.waitset.h, m.readcond.h, 0), "waitset");
  check(dds_waitset_attach(m.waitset.h, m.guard.h, 1), "waitset");
  m.thread = std::thread([&m] { m.run(); });
}

CloudSubscriber::~CloudSubscriber() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stop = true;
  }
  dds_set_guardcondition(impl_->guard.h, true);
  impl_->thread.join();
  // Children before the waitset's and reader's owners: the waitset, then the conditions.
  dds_waitset_detach(impl_->waitset.h, impl_->readcond.h);
  dds_waitset_detach(impl_->waitset.h, impl_->guard.h);
}

std::optional<ReceivedCloud> CloudSubscriber::next(double timeout_s) {
  Impl& m = *impl_;
  Impl::Raw raw;
  {
    std::unique_lock<std::mutex> lock(m.mu);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                              std::chrono::duration<double>(std::max(0.0, timeout_s)));
    m.cv.wait_until(lock, until, [&] { return !m.queue.empty() || !m.failure.empty(); });
    if (!m.failure.empty()) throw Error("ros2: receiving " + m.ros_topic + ": " + m.failure);
    if (m.queue.empty()) return std::nullopt;
    raw = std::move(m.queue.front());
    m.queue.pop_front();
  }
  const std::string name = "ros2 topic " + m.ros_topic;
  const sources::PointCloud2 msg = sources::decode_cdr_pointcloud2(raw.bytes, name);
  ReceivedCloud c;
  c.cloud = sources::pointcloud2_points(msg, name);
  c.stamp = {static_cast<std::int32_t>(msg.stamp_sec), msg.stamp_nanosec};
  c.frame_id = msg.frame_id;
  c.width = msg.width;
  c.height = msg.height;
  c.bytes = raw.bytes.size();
  c.received = raw.received;
  return c;
}

CloudSubscriber::Status CloudSubscriber::status() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  Status s = impl_->st;
  s.queued = impl_->queue.size();
  return s;
}

const std::string& CloudSubscriber::topic() const noexcept { return impl_->ros_topic; }

// ---- loops out ---------------------------------------------------------------------------------

Information6 covariance_of(const Information6& information) {
  const Information6 sym = 0.5 * (information + information.transpose());
  const Eigen::LLT<Information6> llt(sym);
  if (llt.info() != Eigen::Success || !sym.allFinite()) {
    Information6 unknown = Information6::Zero();
    unknown(0, 0) = -1.0;
    return unknown;
  }
  const Information6 cov = llt.solve(Information6::Identity());
  return 0.5 * (cov + cov.transpose());
}

std::string loop_pose_frame(const std::string& frame_id, Stamp match_stamp) {
  char ns[16];
  std::snprintf(ns, sizeof ns, "%09u", static_cast<unsigned>(match_stamp.nanosec));
  return frame_id + "@" + std::to_string(match_stamp.sec) + "." + ns;
}

namespace {
const char* kPoseSuffix = "/loop_pose";
const char* kClosureSuffix = "/loop_closure";
std::string join(const std::string& prefix, const char* suffix) {
  std::string p = prefix;
  while (!p.empty() && p.back() == '/') p.pop_back();
  return p + suffix;
}
}  // namespace

struct LoopPublisher::Impl {
  std::string prefix;
  Writer pose, closure;
  Impl(Participant& p, const std::string& pre, std::uint32_t depth)
      : prefix(pre),
        pose(p, &geometry_msgs_msg_dds__PoseWithCovarianceStamped__desc, join(pre, kPoseSuffix), {true, depth}),
        closure(p, &dsc_msgs_msg_dds__LoopClosure__desc, join(pre, kClosureSuffix), {true, depth}) {}
};

LoopPublisher::LoopPublisher(Participant& p, const std::string& prefix, std::uint32_t depth)
    : impl_(new Impl(p, prefix, depth)) {}
LoopPublisher::~LoopPublisher() = default;

void LoopPublisher::publish(const LoopMessage& l) {
  const Information6 cov = covariance_of(l.information);
  std::string frame = loop_pose_frame(l.frame_id, l.match_stamp);
  std::string frame_id = l.frame_id;
  geometry_msgs_msg_dds__PoseWithCovarianceStamped_ p{};
  set_time(p.header_.stamp_, l.query_stamp);
  p.header_.frame_id_ = frame.data();
  set_pose(p.pose_.pose_, l.pose);
  set_matrix(p.pose_.covariance_, cov);
  impl_->pose.write(&p, pose_topic());

  dsc_msgs_msg_dds__LoopClosure_ c{};
  set_time(c.header_.stamp_, l.query_stamp);
  c.header_.frame_id_ = frame_id.data();
  set_time(c.match_stamp_, l.match_stamp);
  c.query_frame_ = l.query_frame;
  c.match_frame_ = l.match_frame;
  set_pose(c.pose_, l.pose);
  set_matrix(c.information_, l.information);
  set_matrix(c.covariance_, cov);
  c.distance_ = l.distance;
  c.yaw_ = l.yaw;
  c.fitness_ = l.fitness;
  c.rmse_ = l.rmse;
  impl_->closure.write(&c, closure_topic());
}

std::size_t LoopPublisher::subscribers() const { return std::max(impl_->pose.matched(), impl_->closure.matched()); }
bool LoopPublisher::wait_for_acks(double timeout_s) const {
  return impl_->pose.acked(timeout_s) && impl_->closure.acked(timeout_s);
}
std::string LoopPublisher::pose_topic() const { return join(impl_->prefix, kPoseSuffix); }
std::string LoopPublisher::closure_topic() const { return join(impl_->prefix, kClosureSuffix); }

// ---- loops in (back ends, tests) ---------------------------------------------------------------

struct LoopSubscriber::Impl {
  Entity pose_topic, closure_topic, pose, closure, waitset, pose_cond, closure_cond;
  bool had = false;
};

LoopSubscriber::LoopSubscriber(Participant& p, const std::string& prefix, std::uint32_t depth) : impl_(new Impl) {
  Impl& m = *impl_;
  const QosHandle q({true, depth});
  m.pose_topic = Entity(make_topic(p, &geometry_msgs_msg_dds__PoseWithCovarianceStamped__desc, join(prefix, kPoseSuffix)));
  m.closure_topic = Entity(make_topic(p, &dsc_msgs_msg_dds__LoopClosure__desc, join(prefix, kClosureSuffix)));
  m.pose = Entity(check(dds_create_reader(p.handle(), m.pose_topic.h, q.q, nullptr), "cannot subscribe to loop poses"));
  m.closure = Entity(check(dds_create_reader(p.handle(), m.closure_topic.h, q.q, nullptr), "cannot subscribe to loops"));
  m.waitset = Entity(check(dds_create_waitset(p.handle()), "cannot create a waitset"));
  m.pose_cond = Entity(check(dds_create_readcondition(m.pose.h, DDS_ANY_STATE), "read condition"));
  m.closure_cond = Entity(check(dds_create_readcondition(m.closure.h, DDS_ANY_STATE), "read condition"));
  check(dds_waitset_attach(m.waitset.h, m.pose_cond.h, 0), "waitset");
  check(dds_waitset_attach(m.waitset.h, m.closure_cond.h, 1), "waitset");
}

LoopSubscriber::~LoopSubscriber() {
  dds_waitset_detach(impl_->waitset.h, impl_->pose_cond.h);
  dds_waitset_detach(impl_->waitset.h, impl_->closure_cond.h);
}

namespace {
// Takes every sample of `reader` (loaned) and hands each valid one, as a T, to `use`.
template <typename T, typename F>
void take_each(dds_entity_t reader, F&& use) {
  constexpr uint32_t kMax = 32;
  void* samples[kMax];
  dds_sample_info_t info[kMax];
  for (;;) {
    std::fill(std::begin(samples), std::end(samples), nullptr);
    const dds_return_t n = dds_take(reader, samples, info, kMax, kMax);
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i)
      if (info[i].valid_data) use(*static_cast<const T*>(samples[i]));
    dds_return_loan(reader, samples, n);
  }
}

// "<frame>@<sec>.<nanosec>" (loop_pose_frame) -> frame and stamp.
void parse_loop_pose_frame(const std::string& text, LoopMessage& l) {
  const auto at = text.rfind('@');
  l.frame_id = text.substr(0, at);
  if (at == std::string::npos) return;
  const std::string t = text.substr(at + 1);
  const auto dot = t.find('.');
  try {
    l.match_stamp.sec = static_cast<std::int32_t>(std::stol(t.substr(0, dot)));
    if (dot != std::string::npos) l.match_stamp.nanosec = static_cast<std::uint32_t>(std::stoul(t.substr(dot + 1)));
  } catch (const std::exception&) {
    throw Error("ros2: loop pose frame '" + text + "' is not <frame>@<sec>.<nanosec>");
  }
}
}  // namespace

std::vector<ReceivedLoop> LoopSubscriber::take(double timeout_s) {
  Impl& m = *impl_;
  dds_attach_t xs[2];
  dds_waitset_wait(m.waitset.h, xs, 2, duration(timeout_s));
  std::vector<ReceivedLoop> out;
  take_each<dsc_msgs_msg_dds__LoopClosure_>(m.closure.h, [&](const dsc_msgs_msg_dds__LoopClosure_& c) {
    ReceivedLoop r;
    r.loop.query_frame = c.query_frame_;
    r.loop.match_frame = c.match_frame_;
    r.loop.query_stamp = get_time(c.header_.stamp_);
    r.loop.match_stamp = get_time(c.match_stamp_);
    r.loop.frame_id = c.header_.frame_id_ ? c.header_.frame_id_ : "";
    r.loop.pose = get_pose(c.pose_);
    r.loop.information = get_matrix(c.information_);
    r.covariance = get_matrix(c.covariance_);
    r.loop.distance = c.distance_;
    r.loop.yaw = c.yaw_;
    r.loop.fitness = c.fitness_;
    r.loop.rmse = c.rmse_;
    out.push_back(std::move(r));
  });
  take_each<geometry_msgs_msg_dds__PoseWithCovarianceStamped_>(
      m.pose.h, [&](const geometry_msgs_msg_dds__PoseWithCovarianceStamped_& p) {
        ReceivedLoop r;
        r.from_pose = true;
        r.loop.query_frame = r.loop.match_frame = -1;
        r.loop.query_stamp = get_time(p.header_.stamp_);
        parse_loop_pose_frame(p.header_.frame_id_ ? p.header_.frame_id_ : "", r.loop);
        r.loop.pose = get_pose(p.pose_.pose_);
        r.covariance = get_matrix(p.pose_.covariance_);
        r.loop.information = covariance_of(r.covariance);  // the inverse, by the same rule
        r.loop.yaw = std::numeric_limits<double>::quiet_NaN();
        out.push_back(std::move(r));
      });
  dds_subscription_matched_status_t st{};
  dds_get_subscription_matched_status(m.closure.h, &st);
  m.had = m.had || st.total_count > 0;
  return out;
}

std::size_t LoopSubscriber::publishers() const {
  dds_subscription_matched_status_t st{};
  dds_get_subscription_matched_status(impl_->closure.h, &st);
  impl_->had = impl_->had || st.total_count > 0;
  return st.current_count;
}
bool LoopSubscriber::had_publisher() const {
  publishers();
  return impl_->had;
}

// ---- point clouds out (replay, tests) ----------------------------------------------------------

struct CloudPublisher::Impl {
  Writer w;
  std::string ros_topic;
  Impl(Participant& p, const std::string& t, Qos q) : w(p, &sensor_msgs_msg_dds__PointCloud2__desc, t, q), ros_topic(t) {}
};

CloudPublisher::CloudPublisher(Participant& p, const std::string& ros_topic, Qos qos)
    : impl_(new Impl(p, ros_topic, qos)) {}
CloudPublisher::~CloudPublisher() = default;

void CloudPublisher::publish(const PointCloud& cloud, Stamp stamp, const std::string& frame_id) {
  static const char* names[4] = {"x", "y", "z", "intensity"};
  sensor_msgs_msg_dds__PointField_ fields[4];
  for (std::uint32_t k = 0; k < 4; ++k)
    fields[k] = {const_cast<char*>(names[k]), 4 * k, 7 /* FLOAT32 */, 1};
  std::string frame = frame_id;
  sensor_msgs_msg_dds__PointCloud2_ m{};
  set_time(m.header_.stamp_, stamp);
  m.header_.frame_id_ = frame.data();
  m.height_ = 1;
  m.width_ = static_cast<std::uint32_t>(cloud.points.size());
  m.fields_ = {4, 4, fields, false};
  m.is_bigendian_ = false;
  m.point_step_ = sizeof(Point);
  m.row_step_ = static_cast<std::uint32_t>(sizeof(Point) * cloud.points.size());
  // Point is 4 packed float32 (x y z intensity): the data is the points' bytes.
  auto* bytes = reinterpret_cast<std::uint8_t*>(const_cast<Point*>(cloud.points.data()));
  m.data_ = {m.row_step_, m.row_step_, bytes, false};
  m.is_dense_ = true;
  impl_->w.write(&m, "a PointCloud2 on " + impl_->ros_topic);
}

std::size_t CloudPublisher::subscribers() const { return impl_->w.matched(); }
bool CloudPublisher::wait_for_subscribers(std::size_t n, double timeout_s) const {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (impl_->w.matched() < n) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}
bool CloudPublisher::wait_for_acks(double timeout_s) const { return impl_->w.acked(timeout_s); }

// ---- odometry in, optimised path out (nav_msgs) -------------------------------------------------

namespace {
// One reader on one topic.
struct Reader {
  Entity topic, reader;
  Reader(Participant& p, const dds_topic_descriptor_t* desc, const std::string& ros_topic, Qos qos)
      : topic(make_topic(p, desc, ros_topic)) {
    const QosHandle q(qos);
    reader = Entity(check(dds_create_reader(p.handle(), topic.h, q.q, nullptr), "cannot subscribe to " + ros_topic));
  }
};
}  // namespace

struct OdometrySubscriber::Impl : Reader {
  using Reader::Reader;
  std::string frame_id;
};
OdometrySubscriber::OdometrySubscriber(Participant& p, const std::string& ros_topic, Qos qos)
    : impl_(new Impl(p, &nav_msgs_msg_dds__Odometry__desc, ros_topic, qos)) {}
OdometrySubscriber::~OdometrySubscriber() = default;
std::vector<TimedPose> OdometrySubscriber::take() {
  std::vector<TimedPose> out;
  take_each<nav_msgs_msg_dds__Odometry_>(impl_->reader.h, [&](const nav_msgs_msg_dds__Odometry_& o) {
    out.push_back({get_time(o.header_.stamp_), get_pose(o.pose_.pose_)});
    impl_->frame_id = o.header_.frame_id_ ? o.header_.frame_id_ : "";
  });
  return out;
}
const std::string& OdometrySubscriber::frame_id() const noexcept { return impl_->frame_id; }

struct OdometryPublisher::Impl : Writer {
  using Writer::Writer;
};
OdometryPublisher::OdometryPublisher(Participant& p, const std::string& ros_topic, Qos qos)
    : impl_(new Impl(p, &nav_msgs_msg_dds__Odometry__desc, ros_topic, qos)) {}
OdometryPublisher::~OdometryPublisher() = default;
void OdometryPublisher::publish(const TimedPose& pose, const std::string& frame_id, const std::string& child_frame_id) {
  std::string frame = frame_id, child = child_frame_id;
  nav_msgs_msg_dds__Odometry_ o{};
  set_time(o.header_.stamp_, pose.stamp);
  o.header_.frame_id_ = frame.data();
  o.child_frame_id_ = child.data();
  set_pose(o.pose_.pose_, pose.pose);
  impl_->write(&o, "odometry");
}
std::size_t OdometryPublisher::subscribers() const { return impl_->matched(); }
bool OdometryPublisher::wait_for_acks(double timeout_s) const { return impl_->acked(timeout_s); }

struct PathPublisher::Impl : Writer {
  using Writer::Writer;
};
PathPublisher::PathPublisher(Participant& p, const std::string& ros_topic)
    : impl_(new Impl(p, &nav_msgs_msg_dds__Path__desc, ros_topic, {true, 1})) {}
PathPublisher::~PathPublisher() = default;
void PathPublisher::publish(Stamp stamp, const std::string& frame_id, const std::vector<TimedPose>& poses) {
  std::string frame = frame_id;
  std::vector<geometry_msgs_msg_dds__PoseStamped_> ps(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    set_time(ps[i].header_.stamp_, poses[i].stamp);
    ps[i].header_.frame_id_ = frame.data();
    set_pose(ps[i].pose_, poses[i].pose);
  }
  nav_msgs_msg_dds__Path_ m{};
  set_time(m.header_.stamp_, stamp);
  m.header_.frame_id_ = frame.data();
  const auto n = static_cast<std::uint32_t>(ps.size());
  m.poses_ = {n, n, ps.data(), false};
  impl_->write(&m, "a path");
}
bool PathPublisher::wait_for_acks(double timeout_s) const { return impl_->acked(timeout_s); }

struct PathSubscriber::Impl : Reader {
  using Reader::Reader;
};
PathSubscriber::PathSubscriber(Participant& p, const std::string& ros_topic)
    : impl_(new Impl(p, &nav_msgs_msg_dds__Path__desc, ros_topic, {true, 1})) {}
PathSubscriber::~PathSubscriber() = default;
std::optional<std::vector<TimedPose>> PathSubscriber::take() {
  std::optional<std::vector<TimedPose>> out;
  take_each<nav_msgs_msg_dds__Path_>(impl_->reader.h, [&](const nav_msgs_msg_dds__Path_& m) {
    out.emplace();
    for (std::uint32_t i = 0; i < m.poses_._length; ++i)
      out->push_back({get_time(m.poses_._buffer[i].header_.stamp_), get_pose(m.poses_._buffer[i].pose_)});
  });
  return out;
}

}  // namespace dsc::ros2
