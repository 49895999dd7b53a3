// ros_source and ros_sink: amflow's messages on live ROS 1 topics
// (ros_nodes.hpp). The ROS side (roscpp, C++17) is live.hpp's; this file is
// C++20 and sees only the plain mirrors.
#include "ros_nodes.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "amflow/ros_bridge/amflow_adapter.hpp"

namespace amflow::ros_bridge {

const std::array<PortDef, kPortCount> kPorts = {{
    {"imu", "/imu", nullptr, nullptr, "sensor_msgs/Imu: body rates and specific force"},
    {"lidar", "/points", nullptr, nullptr,
     "sensor_msgs/PointCloud2 with a per-point time field (Ouster t, Livox offset_time or "
     "timestamp, Velodyne time)"},
    {"camera", "/camera/image_raw", nullptr, nullptr,
     "sensor_msgs/Image (rgb8, bgr8, mono8), or CompressedImage with camera_transport: "
     "compressed"},
    {"joints", "/joint_states", "", "joints_reference_topic",
     "sensor_msgs/JointState; the servo goals as a second JointState on joints_reference_topic "
     "(empty: none)"},
    {"state", "/odom", nullptr, nullptr, "nav_msgs/Odometry: an estimated base state"},
    {"ground_truth", "/ground_truth/odom", nullptr, nullptr,
     "nav_msgs/Odometry: the true base state (simulators, motion capture)"},
    {"pose", "/pose", nullptr, nullptr, "geometry_msgs/PoseStamped (motion capture, EE pose)"},
    {"ee_plan", "/ee_plan", nullptr, nullptr, "nav_msgs/Path: a policy's EE action chunk"},
    {"command", "/cmd/wrench", "/cmd/joints", "command_joints_topic",
     "the whole-body command: geometry_msgs/WrenchStamped (f world, tau body) + "
     "sensor_msgs/JointState (q_ref, then the gripper) on command_joints_topic, one stamp"},
}};

namespace {

std::string topic_param(const PortDef& d) { return std::string(d.name) + "_topic"; }

// Splits "a, b,c" into names; empty items are an error.
std::vector<std::string> split_names(const std::string& s) {
  std::vector<std::string> out;
  if (s.empty()) return out;
  std::size_t i = 0;
  while (true) {
    const std::size_t j = s.find(',', i);
    std::string item = s.substr(i, j == std::string::npos ? std::string::npos : j - i);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) throw ConfigError("joint_names", "joint_names '" + s + "' has an empty name");
    out.push_back(std::move(item));
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return out;
}

// Which ROS kind each port travels as.
WireKind kind_of(int port, bool compressed) {
  switch (port) {
    case 0: return WireKind::kImu;
    case 1: return WireKind::kCloud;
    case 2: return compressed ? WireKind::kCompressedImage : WireKind::kImage;
    case 3: return WireKind::kJointState;
    case 4:
    case 5: return WireKind::kOdometry;
    case 6: return WireKind::kPose;
    case 7: return WireKind::kPath;
    default: return WireKind::kCommand;
  }
}

// Calls f.template operator()<Msg, Plain>() with port i's amflow message
// and plain mirror (kPorts' order), returning what it returns.
template <class F>
decltype(auto) with_port_types(int i, F&& f) {
  switch (i) {
    case 0: return f.template operator()<msgs::Imu, ImuData>();
    case 1: return f.template operator()<msgs::PointCloud, CloudData>();
    case 2: return f.template operator()<msgs::Image, ImageData>();
    case 3: return f.template operator()<msgs::JointState, JointStateData>();
    case 4:
    case 5: return f.template operator()<msgs::BaseState, BaseStateData>();
    case 6: return f.template operator()<msgs::Pose, PoseData>();
    case 7: return f.template operator()<msgs::EePlan, EePlanData>();
    default: return f.template operator()<msgs::WholeBodyCommand, WholeBodyCommandData>();
  }
}

// Shifts a plain message's stamps by `d` ns (waypoints' times too).
template <class P>
void shift(P& p, std::int64_t d) {
  p.stamp_ns += d;
  if constexpr (std::is_same_v<P, EePlanData>)
    for (auto& w : p.waypoints) w.t_ns += d;
}

}  // namespace

void describe_common(NodeSpec& s) {
  s.param("ros_name", "amflow",
          "this process's ROS node name (a unique suffix is added; one per process)");
  s.param("master_timeout", 5.0,
          "how long to wait for the ROS master (ROS_MASTER_URI) at configure, and for each "
          "later call to it, before it is an error")
      .unit("s")
      .range(0.1, 600.0);
  s.param("time_base", "wall",
          "wall: ROS stamps are the wall clock (amflow stamp + the wall time of the run's "
          "time 0), as on a robot; zero: ROS time = amflow time (sim-time bags, /clock)")
      .choices({"wall", "zero"});
  s.param("queue_size", 10, "ROS queue size of every topic (subscribers: also the node's "
                            "queue; the oldest is dropped, counted, when it is full)")
      .range(1, 100000);
  s.param("world_convention", "enu", "world axes on the ROS side (REP 103: enu)")
      .choices({"enu", "ned"});
  s.param("body_convention", "flu", "body axes on the ROS side (REP 103: flu)")
      .choices({"flu", "frd"});
  s.param("world_frame", "map", "frame_id of world-frame data (REP 105)");
  s.param("base_frame", "base_link", "child_frame_id of base states");
  s.param("imu_frame", "imu_link", "frame_id of IMU samples");
  s.param("lidar_frame", "lidar_link", "frame_id of point clouds");
  s.param("camera_frame", "camera_link", "frame_id of images");
  s.param("ee_frame", "ee_link", "child frame of end-effector poses");
  s.param("joint_names", "",
          "comma-separated joint names of JointState and the command's joints (empty: joint0, "
          "joint1, ...)");
  s.param("gripper_joint_name", "gripper", "the command JointState's last name: the gripper");
  s.param("cloud_time_field", "t", "per-point time field written: t, offset_time, timestamp, "
                                   "time (reading accepts any)")
      .choices({"t", "offset_time", "timestamp", "time"});
  s.param("camera_transport", "raw", "camera: sensor_msgs/Image (raw) or CompressedImage")
      .choices({"raw", "compressed"});
  s.param("jpeg_quality", 90, "compressed images written as JPEG: quality").range(1, 100);
  s.param("imu_gyro_variance", 0.0, "written IMU covariance diagonal (0: unknown)").min(0.0);
  s.param("imu_accel_variance", 0.0, "written IMU covariance diagonal (0: unknown)").min(0.0);
  for (const PortDef& d : kPorts) {
    s.param(topic_param(d), d.topic, std::string("ROS topic of `") + d.name + "`");
    if (d.topic2)
      s.param(d.topic2_param, d.topic2, std::string("second ROS topic of `") + d.name + "`");
  }
}

namespace {

// Reads the shared params into converter options; connects to the master.
ConvertOptions common_options(const Node& n, auto&& param) {
  (void)n;
  ConvertOptions o;
  o.world_convention = param.template operator()<std::string>("world_convention");
  o.body_convention = param.template operator()<std::string>("body_convention");
  o.world_frame = param.template operator()<std::string>("world_frame");
  o.base_frame = param.template operator()<std::string>("base_frame");
  o.imu_frame = param.template operator()<std::string>("imu_frame");
  o.lidar_frame = param.template operator()<std::string>("lidar_frame");
  o.camera_frame = param.template operator()<std::string>("camera_frame");
  o.ee_frame = param.template operator()<std::string>("ee_frame");
  o.joint_names = split_names(param.template operator()<std::string>("joint_names"));
  o.gripper_joint_name = param.template operator()<std::string>("gripper_joint_name");
  o.cloud_time_field = param.template operator()<std::string>("cloud_time_field");
  o.jpeg_quality = param.template operator()<int>("jpeg_quality");
  o.compressed_format = "jpeg";
  o.imu_gyro_variance = param.template operator()<double>("imu_gyro_variance");
  o.imu_accel_variance = param.template operator()<double>("imu_accel_variance");
  std::string why;
  if (!validate_options(o, nullptr, &why)) {
    // The message names the option; map it back to the param where it is one.
    std::string key;
    for (const char* k : {"world_frame", "base_frame", "imu_frame", "lidar_frame", "camera_frame",
                          "ee_frame", "joint_names", "gripper_joint_name"})
      if (why.find(k) != std::string::npos) key = k;
    throw ConfigError(key, why);
  }
  return o;
}

// Port d's topics from the node's params (`param` reads one).
template <class Param>
TopicOptions port_topics(Param&& param, const PortDef& d, int queue_size) {
  TopicOptions t;
  t.topic = param.template operator()<std::string>(topic_param(d).c_str());
  if (d.topic2) t.topic2 = param.template operator()<std::string>(d.topic2_param);
  t.queue_size = queue_size;
  return t;
}

// make() builds port d's publisher or subscriber; what it rejects becomes a
// ConfigError on the param that set it (the second topic's, if it names that).
template <class Make>
auto make_port(const PortDef& d, const TopicOptions& t, Make&& make) -> decltype(make()) {
  try {
    return make();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw ConfigError(d.topic2 && !t.topic2.empty() && what.find(t.topic2) != std::string::npos
                          ? d.topic2_param
                          : topic_param(d),
                      std::string(d.name) + ": " + what);
  } catch (const std::exception& e) {
    throw ConfigError(topic_param(d), std::string(d.name) + ": " + e.what());
  }
}

void connect_master(const std::string& name, double timeout) {
  MasterOptions m;
  m.node_name = name;
  m.timeout_s = timeout;
  try {
    connect(m);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("ros_name", e.what());
  } catch (const std::exception& e) {
    throw ConfigError("master_timeout", e.what());
  }
}

}  // namespace

// ================================================================ ros_source

struct RosSource::Port {
  virtual ~Port() = default;
  virtual int drain(std::int64_t epoch, Node& node) = 0;  // messages published
  virtual void start() = 0;
  virtual TopicStats stats() const = 0;
  std::string name, topic;
  std::uint64_t out_of_order = 0, before_start = 0, published = 0;
  Logger* log = nullptr;
};

namespace {

template <class Msg, class Plain>
struct SourcePort final : RosSource::Port {
  Output<Msg> out;
  Subscriber<Plain> sub;
  Plain buf;
  std::int64_t last = std::numeric_limits<std::int64_t>::min();
  SourcePort(Output<Msg> o, WireKind k, const TopicOptions& t, const ConvertOptions& c)
      : out(o), sub(k, t, c) {}
  void start() override { sub.start(0); }
  TopicStats stats() const override { return sub.stats(); }
  int drain(std::int64_t epoch, Node&) override {
    int n = 0;
    while (sub.poll(&buf)) {
      shift(buf, -epoch);
      if (buf.stamp_ns < 0) {
        // Stamped before this run's time 0 (queued or latched before it
        // started): not part of the run.
        ++before_start;
        continue;
      }
      if (buf.stamp_ns < last) {
        if (out_of_order++ == 0)
          log->warn("'", topic, "': a stamp went backwards (", buf.stamp_ns, " ns after ", last,
                    " ns); such messages are dropped and counted");
        continue;
      }
      last = buf.stamp_ns;
      out.publish(from_plain(buf));
      ++published;
      ++n;
    }
    return n;
  }
};

}  // namespace

RosSource::RosSource() = default;
RosSource::~RosSource() = default;

void RosSource::describe(NodeSpec& s) {
  s.doc(
       "Subscribes to live ROS 1 topics and publishes their messages as amflow messages, "
       "stamped on the run's clock (ROS stamp minus the wall time of the run's time 0): a "
       "robot's drivers in a pipeline. Only connected outputs subscribe. Messages stamped "
       "before the run's start, or earlier than the previous one on their topic, are dropped "
       "and counted. The ROS master must answer within master_timeout.")
      .default_rate(1000.0);
  s.output<msgs::Imu>(kPorts[0].name, kPorts[0].doc);
  s.output<msgs::PointCloud>(kPorts[1].name, kPorts[1].doc);
  s.output<msgs::Image>(kPorts[2].name, kPorts[2].doc);
  s.output<msgs::JointState>(kPorts[3].name, kPorts[3].doc);
  s.output<msgs::BaseState>(kPorts[4].name, kPorts[4].doc);
  s.output<msgs::BaseState>(kPorts[5].name, kPorts[5].doc);
  s.output<msgs::Pose>(kPorts[6].name, kPorts[6].doc);
  s.output<msgs::EePlan>(kPorts[7].name, kPorts[7].doc);
  s.output<msgs::WholeBodyCommand>(kPorts[8].name, kPorts[8].doc);
  describe_common(s);
  s.param("end_after_silence", 0.0,
          "end the run (completed) when no topic has had a message for this long, after the "
          "first one (the robot's side stopped); 0: never")
      .unit("s")
      .min(0.0);
}

void RosSource::configure() {
  auto p = [this]<class T>(const char* k) { return param<T>(k); };
  const ConvertOptions o = common_options(*this, p);
  wall_ = param<std::string>("time_base") == "wall";
  silence_ = param<double>("end_after_silence");
  const bool compressed = param<std::string>("camera_transport") == "compressed";
  std::array<bool, kPortCount> used{};
  bool any = false;
  for (int i = 0; i < kPortCount; ++i) {
    // Connected outputs only: a subscriber nobody reads would still cost
    // its transport.
    const PortDef& d = kPorts[i];
    const bool c =
        with_port_types(i, [&]<class M, class P>() { return output<M>(d.name).connected(); });
    used[i] = c;
    any = any || c;
  }
  if (!any)
    throw ConfigError("", "no output of this ros_source is connected: connect at least one "
                          "(imu, lidar, camera, joints, state, ground_truth, pose, ee_plan, command)");
  connect_master(param<std::string>("ros_name"), param<double>("master_timeout"));
  const int q = param<int>("queue_size");
  for (int i = 0; i < kPortCount; ++i) {
    if (!used[i]) continue;
    const PortDef& d = kPorts[i];
    const TopicOptions t = port_topics(p, d, q);
    const WireKind k = kind_of(i, compressed);
    ports_[i] = make_port(d, t, [&] {
      return with_port_types(i, [&]<class M, class P>() -> std::unique_ptr<Port> {
        return std::make_unique<SourcePort<M, P>>(output<M>(d.name), k, t, o);
      });
    });
    ports_[i]->name = d.name;
    ports_[i]->topic = t.topic;
    ports_[i]->log = &log();
  }
}

void RosSource::start() {
  for (auto& p : ports_)
    if (p) {
      try {
        p->start();
      } catch (const std::exception& e) {
        throw ConfigError(topic_param(kPorts[&p - ports_.data()]), e.what());
      }
    }
  if (!wall_) {
    epoch_ = 0;
    have_epoch_ = true;
  }
}

void RosSource::step(Time now) {
  if (wall_) {
    // The wall time of the run's time 0: a step runs at or after its
    // activation time, so the smallest difference seen is the closest.
    const std::int64_t e = wall_now_ns() - now.ns;
    if (!have_epoch_ || e < epoch_) epoch_ = e;
    have_epoch_ = true;
  }
  int n = 0;
  for (auto& p : ports_)
    if (p) n += p->drain(epoch_, *this);
  if (n > 0) last_message_ = now;
  if (silence_ > 0 && !ended_ && last_message_.ns >= 0 &&
      (now - last_message_).seconds() > silence_) {
    ended_ = true;
    log().info("no ROS message for ", silence_, " s: ending the run");
    end_run("ros_source: no message for end_after_silence");
  }
}

void RosSource::stop() {
  for (const auto& p : ports_) {
    if (!p) continue;
    const TopicStats s = p->stats();
    const std::string k = name() + "." + p->name;
    set_metric(k + ".messages", static_cast<double>(p->published));
    set_metric(k + ".dropped", static_cast<double>(s.dropped));
    set_metric(k + ".conversion_errors", static_cast<double>(s.conversion_errors));
    set_metric(k + ".out_of_order", static_cast<double>(p->out_of_order));
    set_metric(k + ".before_start", static_cast<double>(p->before_start));
    if (s.unpaired) set_metric(k + ".unpaired", static_cast<double>(s.unpaired));
    if (!s.first_error.empty())
      log().warn("'", p->topic, "': ", s.conversion_errors,
                 " messages did not convert; the first: ", s.first_error);
    if (s.messages == 0)
      log().warn("'", p->topic, "': no message in the whole run (`rostopic info ", p->topic,
                 "` shows its publishers)");
  }
}

// ================================================================== ros_sink

struct RosSink::Port {
  virtual ~Port() = default;
  virtual void flush() = 0;
  virtual void set_epoch(std::int64_t e) = 0;
  virtual TopicStats stats() const = 0;
  std::string name, topic;
  Logger* log = nullptr;
  bool warned = false;
};

namespace {

template <class Msg, class Plain>
struct SinkPort final : RosSink::Port {
  Input<Msg> in;
  Publisher<Plain> pub;
  SinkPort(Input<Msg> i, WireKind k, const TopicOptions& t, const ConvertOptions& c)
      : in(i), pub(k, t, c) {}
  void set_epoch(std::int64_t e) override { pub.set_epoch_ns(e); }
  TopicStats stats() const override { return pub.stats(); }
  void flush() override {
    while (auto m = in.pop()) {
      std::string why;
      if (!pub.publish(to_plain(*m), &why) && !warned) {
        warned = true;
        log->warn("'", topic, "': a message did not convert (not published, counted): ", why);
      }
    }
  }
};

constexpr InputOptions kSinkInput{false, true, 64};

}  // namespace

RosSink::RosSink() = default;
RosSink::~RosSink() = default;

void RosSink::describe(NodeSpec& s) {
  s.doc(
       "Publishes amflow messages on live ROS 1 topics as the standard types (docs/ros.md): "
       "every message its connected inputs received since its last step, in order (each input "
       "queues 64). ROS stamps are the amflow stamps plus the wall time of the run's time 0 "
       "(time_base: wall) or equal to them (zero). Optionally /tf from a base state and /clock. "
       "The ROS master must answer within master_timeout.")
      .default_rate(1000.0);
  s.input<msgs::Imu>(kPorts[0].name, kPorts[0].doc, kSinkInput);
  s.input<msgs::PointCloud>(kPorts[1].name, kPorts[1].doc, kSinkInput);
  s.input<msgs::Image>(kPorts[2].name, kPorts[2].doc, kSinkInput);
  s.input<msgs::JointState>(kPorts[3].name, kPorts[3].doc, kSinkInput);
  s.input<msgs::BaseState>(kPorts[4].name, kPorts[4].doc, kSinkInput);
  s.input<msgs::BaseState>(kPorts[5].name, kPorts[5].doc, kSinkInput);
  s.input<msgs::Pose>(kPorts[6].name, kPorts[6].doc, kSinkInput);
  s.input<msgs::EePlan>(kPorts[7].name, kPorts[7].doc, kSinkInput);
  s.input<msgs::WholeBodyCommand>(kPorts[8].name, kPorts[8].doc, kSinkInput);
  describe_common(s);
  s.param("publish_tf", "none",
          "also publish /tf world_frame -> base_frame from the `state` or the `ground_truth` "
          "input")
      .choices({"none", "state", "ground_truth"});
  s.param("publish_clock", false,
          "publish /clock (rosgraph_msgs/Clock) at every step: the run's time through the "
          "time base, for ROS nodes with /use_sim_time");
}

void RosSink::configure() {
  auto p = [this]<class T>(const char* k) { return param<T>(k); };
  const ConvertOptions o = common_options(*this, p);
  wall_ = param<std::string>("time_base") == "wall";
  const bool compressed = param<std::string>("camera_transport") == "compressed";
  const std::string tf = param<std::string>("publish_tf");
  std::array<bool, kPortCount> used{};
  bool any = param<bool>("publish_clock");
  for (int i = 0; i < kPortCount; ++i) {
    const PortDef& d = kPorts[i];
    const bool c =
        with_port_types(i, [&]<class M, class P>() { return input<M>(d.name).connected(); });
    used[i] = c;
    any = any || c;
  }
  if (!any)
    throw ConfigError("", "no input of this ros_sink is connected and publish_clock is off: it "
                          "would publish nothing");
  if (tf != "none" && !used[tf == "state" ? 4 : 5])
    throw ConfigError("publish_tf", "publish_tf: " + tf + " but the input `" + tf +
                                        "` is not connected");
  connect_master(param<std::string>("ros_name"), param<double>("master_timeout"));
  const int q = param<int>("queue_size");
  for (int i = 0; i < kPortCount; ++i) {
    if (!used[i]) continue;
    const PortDef& d = kPorts[i];
    TopicOptions t = port_topics(p, d, q);
    t.tf = (i == 4 && tf == "state") || (i == 5 && tf == "ground_truth");
    const WireKind k = kind_of(i, compressed);
    ports_[i] = make_port(d, t, [&] {
      return with_port_types(i, [&]<class M, class P>() -> std::unique_ptr<Port> {
        return std::make_unique<SinkPort<M, P>>(input<M>(d.name), k, t, o);
      });
    });
    ports_[i]->name = d.name;
    ports_[i]->topic = t.topic;
    ports_[i]->log = &log();
  }
  if (param<bool>("publish_clock")) clock_ = std::make_unique<ClockPublisher>();
}

void RosSink::start() {
  if (!wall_) {
    epoch_ = 0;
    have_epoch_ = true;
    for (auto& p : ports_)
      if (p) p->set_epoch(0);
  }
}

void RosSink::step(Time now) {
  if (wall_) {
    const std::int64_t e = wall_now_ns() - now.ns;
    if (!have_epoch_ || e < epoch_) {
      epoch_ = e;
      for (auto& p : ports_)
        if (p) p->set_epoch(e);
    }
    have_epoch_ = true;
  }
  for (auto& p : ports_)
    if (p) p->flush();
  if (clock_) clock_->publish(epoch_ + now.ns);
}

void RosSink::stop() {
  for (const auto& p : ports_) {
    if (!p) continue;
    const TopicStats s = p->stats();
    const std::string k = name() + "." + p->name;
    set_metric(k + ".messages", static_cast<double>(s.messages));
    set_metric(k + ".conversion_errors", static_cast<double>(s.conversion_errors));
    set_metric(k + ".subscribers", static_cast<double>(s.peers));
  }
}

}  // namespace amflow::ros_bridge
