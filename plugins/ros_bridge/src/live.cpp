// Live ROS 1 topics (live.hpp): roscpp publishers and subscribers of the
// plain messages, through the converters of convert.hpp.
#include "amflow/ros_bridge/live.hpp"

#include <ros/callback_queue.h>
#include <ros/master.h>
#include <ros/names.h>
#include <ros/ros.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <utility>

#include "amflow/ros_bridge/convert.hpp"

namespace amflow::ros_bridge {

// ------------------------------------------------------------- the master

namespace {

std::mutex g_init_mutex;
bool g_initialised = false;
std::atomic<bool> g_connected{false};
std::unique_ptr<ros::AsyncSpinner> g_spinner;  // never destroyed: roscpp lives until exit
std::unique_ptr<ros::NodeHandle> g_node;

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

bool wait_for_master(double timeout_s) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(0.0, timeout_s));
  while (true) {
    if (ros::master::check()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace

void connect(const MasterOptions& options) {
  std::lock_guard lock(g_init_mutex);
  if (!g_initialised) {
    std::string why;
    if (!ros::names::validate(options.node_name, why) || options.node_name.empty() ||
        options.node_name.find('/') != std::string::npos)
      throw std::invalid_argument("ROS node name '" + options.node_name +
                                  "' is not a valid base name (letters, digits, _)");
    ros::M_string remappings;
    // NoSigintHandler: amflow's own Ctrl-C handling stays in charge;
    // AnonymousName: two amflow processes on one master do not evict each other.
    ros::init(remappings, options.node_name,
              ros::init_options::NoSigintHandler | ros::init_options::AnonymousName |
                  ros::init_options::NoRosout);
    g_initialised = true;
  }
  // Every master call retries only this long (roscpp's default is for ever).
  ros::master::setRetryTimeout(ros::WallDuration(std::max(0.1, options.timeout_s)));
  if (!wait_for_master(options.timeout_s)) {
    g_connected = false;
    throw std::runtime_error("no ROS master answers at " + ros::master::getURI() + " after " +
                             seconds_text(options.timeout_s) +
                             " s: start one (`roscore`), or point ROS_MASTER_URI at the robot's");
  }
  if (!g_node) {
    g_node = std::make_unique<ros::NodeHandle>();
    g_spinner = std::make_unique<ros::AsyncSpinner>(1);
    g_spinner->start();
  }
  g_connected = true;
}

std::string master_uri() { return ros::master::getURI(); }
bool connected() { return g_connected; }

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool valid_topic(const std::string& topic, std::string* why) {
  std::string error;
  if (topic.empty()) {
    if (why) *why = "a topic name is empty";
    return false;
  }
  if (!ros::names::validate(topic, error)) {
    if (why) *why = "'" + topic + "' is not a valid ROS topic name: " + error;
    return false;
  }
  return true;
}

const char* ros_type_name(WireKind kind) {
  switch (kind) {
    case WireKind::kImu: return "sensor_msgs/Imu";
    case WireKind::kCloud: return "sensor_msgs/PointCloud2";
    case WireKind::kImage: return "sensor_msgs/Image";
    case WireKind::kCompressedImage: return "sensor_msgs/CompressedImage";
    case WireKind::kJointState: return "sensor_msgs/JointState";
    case WireKind::kPose: return "geometry_msgs/PoseStamped";
    case WireKind::kOdometry: return "nav_msgs/Odometry";
    case WireKind::kPath: return "nav_msgs/Path";
    case WireKind::kCommand: return "geometry_msgs/WrenchStamped";
  }
  return "?";
}

namespace {

ros::NodeHandle& node() {
  if (!g_node) throw std::logic_error("ros_bridge: connect() to the master first");
  return *g_node;
}

// Which kinds a plain type may travel as, and whether topic2 is needed.
template <class T>
bool kind_fits(WireKind k) {
  if constexpr (std::is_same_v<T, ImuData>) return k == WireKind::kImu;
  if constexpr (std::is_same_v<T, CloudData>) return k == WireKind::kCloud;
  if constexpr (std::is_same_v<T, ImageData>)
    return k == WireKind::kImage || k == WireKind::kCompressedImage;
  if constexpr (std::is_same_v<T, JointStateData>) return k == WireKind::kJointState;
  if constexpr (std::is_same_v<T, PoseData>) return k == WireKind::kPose;
  if constexpr (std::is_same_v<T, BaseStateData>) return k == WireKind::kOdometry;
  if constexpr (std::is_same_v<T, EePlanData>) return k == WireKind::kPath;
  if constexpr (std::is_same_v<T, WholeBodyCommandData>) return k == WireKind::kCommand;
  return false;
}

// Whether from_ros() reads ROS message M into plain T.
template <class M, class T, class = void>
struct reads : std::false_type {};
template <class M, class T>
struct reads<M, T,
             std::void_t<decltype(from_ros(std::declval<const M&>(),
                                           std::declval<const ResolvedOptions&>(),
                                           std::declval<T*>(), std::declval<std::string*>()))>>
    : std::true_type {};

template <class T>
ResolvedOptions check(WireKind kind, const TopicOptions& t, const ConvertOptions& options) {
  if (!kind_fits<T>(kind))
    throw std::invalid_argument(std::string("ros_bridge: this message cannot travel as ") +
                                ros_type_name(kind));
  std::string why;
  if (!valid_topic(t.topic, &why)) throw std::invalid_argument(why);
  if (kind == WireKind::kCommand && t.topic2.empty())
    throw std::invalid_argument("the whole-body command's joint topic (topic2) is empty");
  if (!t.topic2.empty()) {
    if (!valid_topic(t.topic2, &why)) throw std::invalid_argument(why);
    if (t.topic2 == t.topic)
      throw std::invalid_argument("'" + t.topic + "' is given for both halves of one message");
  }
  if (t.queue_size < 1)
    throw std::invalid_argument("queue size " + std::to_string(t.queue_size) + " (at least 1)");
  return resolve_options(options);
}

}  // namespace

// ------------------------------------------------------------- Publisher

template <class T>
struct Publisher<T>::Impl {
  WireKind kind;
  TopicOptions topic;
  ResolvedOptions o;
  ros::Publisher pub, pub2, tf_pub;
  // Kept between messages, with their buffers (a cloud's 480 kB).
  sensor_msgs::Imu imu;
  sensor_msgs::PointCloud2 cloud;
  sensor_msgs::Image image;
  sensor_msgs::CompressedImage compressed;
  sensor_msgs::JointState joints, joints2;
  geometry_msgs::PoseStamped pose;
  nav_msgs::Odometry odom;
  nav_msgs::Path path;
  geometry_msgs::WrenchStamped wrench;
  tf2_msgs::TFMessage tf;
  std::vector<TransformData> transforms{1};
  mutable std::mutex m;
  TopicStats stats;

  bool fail(std::string* why, const std::string& e) {
    std::lock_guard lock(m);
    ++stats.conversion_errors;
    if (stats.first_error.empty()) stats.first_error = e;
    if (why) *why = e;
    return false;
  }
};

template <class T>
Publisher<T>::Publisher(WireKind kind, const TopicOptions& t, const ConvertOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->kind = kind;
  impl_->topic = t;
  impl_->o = check<T>(kind, t, options);
  ros::NodeHandle& nh = node();
  const auto q = static_cast<std::uint32_t>(t.queue_size);
  switch (kind) {
    case WireKind::kImu: impl_->pub = nh.advertise<sensor_msgs::Imu>(t.topic, q, t.latch); break;
    case WireKind::kCloud:
      impl_->pub = nh.advertise<sensor_msgs::PointCloud2>(t.topic, q, t.latch);
      break;
    case WireKind::kImage: impl_->pub = nh.advertise<sensor_msgs::Image>(t.topic, q, t.latch); break;
    case WireKind::kCompressedImage:
      impl_->pub = nh.advertise<sensor_msgs::CompressedImage>(t.topic, q, t.latch);
      break;
    case WireKind::kJointState:
      impl_->pub = nh.advertise<sensor_msgs::JointState>(t.topic, q, t.latch);
      if (!t.topic2.empty()) impl_->pub2 = nh.advertise<sensor_msgs::JointState>(t.topic2, q, t.latch);
      break;
    case WireKind::kPose:
      impl_->pub = nh.advertise<geometry_msgs::PoseStamped>(t.topic, q, t.latch);
      break;
    case WireKind::kOdometry:
      impl_->pub = nh.advertise<nav_msgs::Odometry>(t.topic, q, t.latch);
      if (t.tf) impl_->tf_pub = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
      break;
    case WireKind::kPath: impl_->pub = nh.advertise<nav_msgs::Path>(t.topic, q, t.latch); break;
    case WireKind::kCommand:
      impl_->pub = nh.advertise<geometry_msgs::WrenchStamped>(t.topic, q, t.latch);
      impl_->pub2 = nh.advertise<sensor_msgs::JointState>(t.topic2, q, t.latch);
      break;
  }
  if (!impl_->pub)
    throw std::runtime_error("could not advertise '" + t.topic + "' at " + master_uri());
}

template <class T>
Publisher<T>::~Publisher() = default;

template <class T>
void Publisher<T>::set_epoch_ns(std::int64_t epoch_ns) {
  impl_->o.raw.epoch_ns = epoch_ns;
}

template <class T>
bool Publisher<T>::publish(const T& msg, std::string* why) {
  Impl& p = *impl_;
  std::string e;
  bool ok = false;
  if constexpr (std::is_same_v<T, ImuData>) {
    ok = to_ros(msg, p.o, &p.imu, &e);
    if (ok) p.pub.publish(p.imu);
  } else if constexpr (std::is_same_v<T, CloudData>) {
    ok = to_ros(msg, p.o, &p.cloud, &e);
    if (ok) p.pub.publish(p.cloud);
  } else if constexpr (std::is_same_v<T, ImageData>) {
    if (p.kind == WireKind::kImage) {
      ok = to_ros(msg, p.o, &p.image, &e);
      if (ok) p.pub.publish(p.image);
    } else {
      ok = to_ros(msg, p.o, &p.compressed, &e);
      if (ok) p.pub.publish(p.compressed);
    }
  } else if constexpr (std::is_same_v<T, JointStateData>) {
    ok = to_ros(msg, p.o, &p.joints, &e) &&
         (!p.pub2 || msg.reference.empty() || to_ros_reference(msg, p.o, &p.joints2, &e));
    if (ok) {
      // References first: a subscriber attaches them to the equal-stamped
      // state when that arrives.
      if (p.pub2 && !msg.reference.empty()) p.pub2.publish(p.joints2);
      p.pub.publish(p.joints);
    }
  } else if constexpr (std::is_same_v<T, PoseData>) {
    ok = to_ros(msg, p.o, &p.pose, &e);
    if (ok) p.pub.publish(p.pose);
  } else if constexpr (std::is_same_v<T, BaseStateData>) {
    ok = to_ros(msg, p.o, &p.odom, &e) &&
         (!p.tf_pub || (base_transform(msg, p.o, &p.transforms[0], &e) &&
                        to_ros(p.transforms, p.o, &p.tf, &e)));
    if (ok) {
      p.pub.publish(p.odom);
      if (p.tf_pub) p.tf_pub.publish(p.tf);
    }
  } else if constexpr (std::is_same_v<T, EePlanData>) {
    ok = to_ros(msg, p.o, &p.path, &e);
    if (ok) p.pub.publish(p.path);
  } else if constexpr (std::is_same_v<T, WholeBodyCommandData>) {
    ok = to_ros(msg, p.o, &p.wrench, &p.joints, &e);
    if (ok) {
      // Joints first: a subscriber pairs the halves when the wrench arrives.
      p.pub2.publish(p.joints);
      p.pub.publish(p.wrench);
    }
  }
  if (!ok) return p.fail(why, e);
  std::lock_guard lock(p.m);
  ++p.stats.messages;
  return true;
}

template <class T>
TopicStats Publisher<T>::stats() const {
  std::lock_guard lock(impl_->m);
  TopicStats s = impl_->stats;
  s.peers = static_cast<int>(impl_->pub.getNumSubscribers());
  return s;
}

// ------------------------------------------------------------ Subscriber

template <class T>
struct Subscriber<T>::Impl {
  WireKind kind;
  TopicOptions topic;
  ResolvedOptions o;
  ros::Subscriber sub, sub2;
  mutable std::mutex m;
  std::condition_variable cv;
  std::deque<T> queue;
  TopicStats stats;
  sensor_msgs::JointState::ConstPtr half_reference;  // kJointState's newest references

  void push(T&& v) {
    {
      std::lock_guard lock(m);
      ++stats.messages;
      if (queue.size() >= static_cast<std::size_t>(topic.queue_size)) {
        queue.pop_front();
        ++stats.dropped;
      }
      queue.push_back(std::move(v));
    }
    cv.notify_one();
  }
  void error(const std::string& e) {
    std::lock_guard lock(m);
    ++stats.conversion_errors;
    if (stats.first_error.empty()) stats.first_error = e;
  }
  template <class M>
  void on(const boost::shared_ptr<const M>& msg) {
    if constexpr (reads<M, T>::value) {
      T v;
      std::string e;
      if (from_ros(*msg, o, &v, &e))
        push(std::move(v));
      else
        error(e);
    }
  }
  // The command's halves come on two connections, so either may come first
  // and one may overtake the other by a few messages: each side keeps its
  // last kHalves halves, and a half pairs with the other side's of the same
  // stamp; what is older than a pair never will (counted as unpaired).
  static constexpr std::size_t kHalves = 16;
  std::deque<sensor_msgs::JointState::ConstPtr> halves_joints;
  std::deque<geometry_msgs::WrenchStamped::ConstPtr> halves_wrench;
  template <class Mine, class Other>
  bool match(const ros::Time& stamp, std::deque<Mine>& mine, std::deque<Other>& other,
             const Mine& m, Other* found) {
    for (std::size_t i = 0; i < other.size(); ++i) {
      if (other[i]->header.stamp != stamp) continue;
      *found = other[i];
      stats.unpaired += i;  // the other side's older halves
      other.erase(other.begin(), other.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      while (!mine.empty() && mine.front()->header.stamp < stamp) {
        mine.pop_front();
        ++stats.unpaired;
      }
      return true;
    }
    mine.push_back(m);
    if (mine.size() > kHalves) {
      mine.pop_front();
      ++stats.unpaired;
    }
    return false;
  }
  void on_command_joints(const sensor_msgs::JointState::ConstPtr& j) {
    if constexpr (std::is_same_v<T, WholeBodyCommandData>) {
      geometry_msgs::WrenchStamped::ConstPtr w;
      {
        std::lock_guard lock(m);
        if (!match(j->header.stamp, halves_joints, halves_wrench, j, &w)) return;
      }
      pair(*w, *j);
    }
  }
  void on_command_wrench(const geometry_msgs::WrenchStamped::ConstPtr& w) {
    if constexpr (std::is_same_v<T, WholeBodyCommandData>) {
      sensor_msgs::JointState::ConstPtr j;
      {
        std::lock_guard lock(m);
        if (!match(w->header.stamp, halves_wrench, halves_joints, w, &j)) return;
      }
      pair(*w, *j);
    }
  }
  void pair(const geometry_msgs::WrenchStamped& w, const sensor_msgs::JointState& j) {
    if constexpr (std::is_same_v<T, WholeBodyCommandData>) {
      T v;
      std::string e;
      if (from_ros(w, j, o, &v, &e))
        push(std::move(v));
      else
        error(e);
    }
  }
  // Joint states with references on topic2: each state carries the newest
  // references received (servo goals change at the command's rate; a state
  // is never held back waiting for them).
  void on_reference(const sensor_msgs::JointState::ConstPtr& r) {
    std::lock_guard lock(m);
    half_reference = r;
  }
  void on_joints(const sensor_msgs::JointState::ConstPtr& msg) {
    if constexpr (std::is_same_v<T, JointStateData>) {
      T v;
      std::string e;
      if (!from_ros(*msg, o, &v, &e)) return error(e);
      {
        std::lock_guard lock(m);
        if (half_reference) v.reference = half_reference->position;
      }
      push(std::move(v));
    }
  }
};

template <class T>
Subscriber<T>::Subscriber(WireKind kind, const TopicOptions& t, const ConvertOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->kind = kind;
  impl_->topic = t;
  impl_->o = check<T>(kind, t, options);
}

template <class T>
Subscriber<T>::~Subscriber() {
  // Unsubscribe before the queue goes: roscpp waits for running callbacks.
  impl_->sub.shutdown();
  impl_->sub2.shutdown();
}

template <class T>
void Subscriber<T>::start(std::int64_t epoch_ns) {
  Impl* p = impl_.get();
  p->o.raw.epoch_ns = epoch_ns;
  ros::NodeHandle& nh = node();
  const auto q = static_cast<std::uint32_t>(p->topic.queue_size);
  const std::string& t = p->topic.topic;
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  switch (p->kind) {
    case WireKind::kImu:
      p->sub = nh.subscribe(t, q, &Impl::template on<sensor_msgs::Imu>, p, hints);
      break;
    case WireKind::kCloud:
      p->sub = nh.subscribe(t, q, &Impl::template on<sensor_msgs::PointCloud2>, p, hints);
      break;
    case WireKind::kImage:
      p->sub = nh.subscribe(t, q, &Impl::template on<sensor_msgs::Image>, p, hints);
      break;
    case WireKind::kCompressedImage:
      p->sub = nh.subscribe(t, q, &Impl::template on<sensor_msgs::CompressedImage>, p, hints);
      break;
    case WireKind::kJointState:
      p->sub = nh.subscribe(t, q, &Impl::on_joints, p, hints);
      if (!p->topic.topic2.empty())
        p->sub2 = nh.subscribe(p->topic.topic2, q, &Impl::on_reference, p, hints);
      break;
    case WireKind::kPose:
      p->sub = nh.subscribe(t, q, &Impl::template on<geometry_msgs::PoseStamped>, p, hints);
      break;
    case WireKind::kOdometry:
      p->sub = nh.subscribe(t, q, &Impl::template on<nav_msgs::Odometry>, p, hints);
      break;
    case WireKind::kPath:
      p->sub = nh.subscribe(t, q, &Impl::template on<nav_msgs::Path>, p, hints);
      break;
    case WireKind::kCommand:
      p->sub = nh.subscribe(t, q, &Impl::on_command_wrench, p, hints);
      p->sub2 = nh.subscribe(p->topic.topic2, q, &Impl::on_command_joints, p, hints);
      break;
  }
  if (!p->sub) throw std::runtime_error("could not subscribe to '" + t + "' at " + master_uri());
}

template <class T>
bool Subscriber<T>::poll(T* out) {
  std::lock_guard lock(impl_->m);
  if (impl_->queue.empty()) return false;
  *out = std::move(impl_->queue.front());
  impl_->queue.pop_front();
  return true;
}

template <class T>
bool Subscriber<T>::wait(T* out, double timeout_s) {
  std::unique_lock lock(impl_->m);
  if (!impl_->cv.wait_for(lock, std::chrono::duration<double>(timeout_s),
                          [&] { return !impl_->queue.empty(); }))
    return false;
  *out = std::move(impl_->queue.front());
  impl_->queue.pop_front();
  return true;
}

template <class T>
TopicStats Subscriber<T>::stats() const {
  std::lock_guard lock(impl_->m);
  TopicStats s = impl_->stats;
  s.peers = impl_->sub ? static_cast<int>(impl_->sub.getNumPublishers()) : 0;
  return s;
}

// Specialised for exactly the plain types live.hpp lists.
#define AMFLOW_ROS_LIVE_INSTANTIATE(T) \
  template class Publisher<T>;         \
  template class Subscriber<T>;
AMFLOW_ROS_LIVE_INSTANTIATE(ImuData)
AMFLOW_ROS_LIVE_INSTANTIATE(CloudData)
AMFLOW_ROS_LIVE_INSTANTIATE(ImageData)
AMFLOW_ROS_LIVE_INSTANTIATE(JointStateData)
AMFLOW_ROS_LIVE_INSTANTIATE(PoseData)
AMFLOW_ROS_LIVE_INSTANTIATE(BaseStateData)
AMFLOW_ROS_LIVE_INSTANTIATE(EePlanData)
AMFLOW_ROS_LIVE_INSTANTIATE(WholeBodyCommandData)
#undef AMFLOW_ROS_LIVE_INSTANTIATE

// ------------------------------------------------------------------ /clock

struct ClockPublisher::Impl {
  ros::Publisher pub;
  rosgraph_msgs::Clock msg;
};

ClockPublisher::ClockPublisher() : impl_(std::make_unique<Impl>()) {
  impl_->pub = node().advertise<rosgraph_msgs::Clock>("/clock", 1);
}
ClockPublisher::~ClockPublisher() = default;

void ClockPublisher::publish(std::int64_t ros_time_ns) {
  if (ros_time_ns < 0) ros_time_ns = 0;
  impl_->msg.clock.fromNSec(static_cast<std::uint64_t>(ros_time_ns));
  impl_->pub.publish(impl_->msg);
}

}  // namespace amflow::ros_bridge
