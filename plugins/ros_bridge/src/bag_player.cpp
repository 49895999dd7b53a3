// The `bag_player` node (docs/ros.md, "Replaying a bag"): a ROS 1 bag read
// whole at configure through BagReader, converted with from_plain() into
// amflow messages, restamped onto node time, and published at each step in
// bag order per output, deterministically. No ROS header here (C++20).

#include "bag_player.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "amflow/msgs/all.hpp"
#include "amflow/ros_bridge/amflow_adapter.hpp"
#include "amflow/ros_bridge/bag.hpp"

namespace amflow::ros_bridge {

namespace {

/// The outputs, their message types and the ROS types their topics may hold.
enum class Kind { kImu, kCloud, kImage, kJoints, kBaseState, kPose, kPlan, kCommand };

struct OutputDef {
  const char* name;
  Kind kind;
  const char* ros_types;  // for messages: "sensor_msgs/Image or ..."
  const char* doc;
};

constexpr OutputDef kOutputs[] = {
    {"imu", Kind::kImu, "sensor_msgs/Imu", "IMU samples (sensor_msgs/Imu)"},
    {"lidar", Kind::kCloud, "sensor_msgs/PointCloud2",
     "scans (sensor_msgs/PointCloud2), published at the scan's end (stamp + duration)"},
    {"camera", Kind::kImage, "sensor_msgs/Image or sensor_msgs/CompressedImage",
     "images (sensor_msgs/Image or CompressedImage), RGB8 or MONO8"},
    {"joints", Kind::kJoints, "sensor_msgs/JointState",
     "joint states (sensor_msgs/JointState; references from joints_reference_topic)"},
    {"state", Kind::kBaseState, "nav_msgs/Odometry", "a base state (nav_msgs/Odometry)"},
    {"ground_truth", Kind::kBaseState, "nav_msgs/Odometry",
     "a second base state (nav_msgs/Odometry), e.g. the true one"},
    {"pose", Kind::kPose, "geometry_msgs/PoseStamped",
     "poses (geometry_msgs/PoseStamped), e.g. motion capture"},
    {"ee_plan", Kind::kPlan, "nav_msgs/Path", "end-effector plans (nav_msgs/Path)"},
    {"command", Kind::kCommand, "geometry_msgs/WrenchStamped",
     "whole-body commands (geometry_msgs/WrenchStamped + sensor_msgs/JointState on "
     "command_joints_topic)"},
};

bool accepts(Kind k, const std::string& type) {
  switch (k) {
    case Kind::kImu:
      return type == "sensor_msgs/Imu";
    case Kind::kCloud:
      return type == "sensor_msgs/PointCloud2";
    case Kind::kImage:
      return type == "sensor_msgs/Image" || type == "sensor_msgs/CompressedImage";
    case Kind::kJoints:
      return type == "sensor_msgs/JointState";
    case Kind::kBaseState:
      return type == "nav_msgs/Odometry";
    case Kind::kPose:
      return type == "geometry_msgs/PoseStamped";
    case Kind::kPlan:
      return type == "nav_msgs/Path";
    case Kind::kCommand:
      return type == "geometry_msgs/WrenchStamped";
  }
  return false;
}

std::string seconds(std::int64_t ns) {
  char b[48];
  std::snprintf(b, sizeof b, "%.9g s", static_cast<double>(ns) * 1e-9);
  return b;
}

// A bag time exactly, to the ns: "1700000000.005000000 s" (a double's
// 9 significant digits would round it to the second).
std::string exact_seconds(std::int64_t ns) {
  const std::int64_t sec = ns / 1000000000, rem = ns % 1000000000;
  char b[48];
  std::snprintf(b, sizeof b, "%s%lld.%09lld s", ns < 0 ? "-" : "",
                static_cast<long long>(sec < 0 ? -sec : sec),
                static_cast<long long>(rem < 0 ? -rem : rem));
  return b;
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  return a / b - ((a % b != 0) && ((a < 0) != (b < 0)) ? 1 : 0);
}

std::string count_of(std::uint64_t n, const std::string& what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

std::vector<std::string> split_names(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    const auto a = item.find_first_not_of(" \t");
    const auto b = item.find_last_not_of(" \t");
    if (a != std::string::npos) out.push_back(item.substr(a, b - a + 1));
  }
  return out;
}

// Node time of a message's stamp and its waypoints.
template <class M>
void restamp(M& m, std::int64_t origin) {
  m.stamp = Time{m.stamp.ns - origin};
  if constexpr (std::is_same_v<M, msgs::EePlan>)
    for (auto& w : m.waypoints) w.t = Time{w.t.ns - origin};
}

}  // namespace

struct BagPlayer::Track {
  std::string output, key, topic, type;
  double latency = 0.0;
  std::uint64_t published = 0, out_of_order = 0, before_start = 0;
  std::vector<std::int64_t> due;  // node ns, non-decreasing
  std::size_t next = 0;
  std::int64_t last_ns = std::numeric_limits<std::int64_t>::min();  // bag order check
  std::int64_t first_ooo_ns = 0, first_ooo_prev_ns = 0;
  virtual ~Track() = default;
  virtual bool connected() const = 0;
  virtual std::size_t size() const = 0;
  virtual std::int64_t first_stamp() const = 0;  // bag ns; only when size() > 0
  /// Drops what precedes `origin`, restamps, computes the due times.
  virtual void finish(std::int64_t origin) = 0;
  virtual void publish(std::size_t i) = 0;
};

namespace {

template <class T>
struct TypedTrack final : BagPlayer::Track {
  Output<T> out;
  std::vector<std::shared_ptr<T>> building;  // bag stamps, until finish()
  std::vector<std::shared_ptr<const T>> msgs;
  bool connected() const override { return out.connected(); }
  std::size_t size() const override { return building.size() + msgs.size(); }
  std::int64_t first_stamp() const override { return building.front()->stamp.ns; }

  /// Appends a message in bag order; one stamped before the previous one of
  /// this topic is dropped and counted.
  void add(T m) {
    if (m.stamp.ns < last_ns) {
      if (out_of_order++ == 0) {
        first_ooo_ns = m.stamp.ns;
        first_ooo_prev_ns = last_ns;
      }
      return;
    }
    last_ns = m.stamp.ns;
    building.push_back(std::make_shared<T>(std::move(m)));
  }

  void finish(std::int64_t origin) override {
    msgs.reserve(building.size());
    due.reserve(building.size());
    const auto lat = static_cast<std::int64_t>(std::llround(latency * 1e9));
    std::int64_t prev = std::numeric_limits<std::int64_t>::min();
    for (auto& m : building) {
      if (m->stamp.ns < origin) {
        ++before_start;
        continue;
      }
      restamp(*m, origin);
      std::int64_t d = m->stamp.ns + lat;
      if constexpr (std::is_same_v<T, msgs::PointCloud>)
        d += static_cast<std::int64_t>(std::llround(std::max(m->duration, 0.0) * 1e9));
      prev = std::max(prev, d);
      due.push_back(prev);
      msgs.push_back(std::move(m));
    }
    building.clear();
    building.shrink_to_fit();
  }

  void publish(std::size_t i) override { out.publish(msgs[i]); }
};

// Converts a single-topic payload into its track's message, counting the
// scans without per-point times and the points the converter dropped.
struct PayloadSink {
  double lidar_duration = 0.0;  // s; 0: the scan's own
  std::size_t timeless_clouds = 0, dropped_points = 0;

  void add(BagPlayer::Track* t, const BagPayload& payload) {
    std::visit(
        [&](const auto& d) {
          using D = std::decay_t<decltype(d)>;
          if constexpr (std::is_same_v<D, WrenchData> || std::is_same_v<D, TfData>) {
            // not an output's payload: excluded by BagTopics::check
          } else {
            using M = decltype(from_plain(d));
            auto* tt = dynamic_cast<TypedTrack<M>*>(t);
            if (!tt) return;
            if constexpr (std::is_same_v<D, CloudData>) {
              if (d.time_field.empty()) ++timeless_clouds;
              dropped_points += d.dropped_points;
            }
            M msg = from_plain(d);
            if constexpr (std::is_same_v<D, CloudData>)
              if (lidar_duration > 0) msg.duration = lidar_duration;
            tt->add(std::move(msg));
          }
        },
        payload);
  }
};

}  // namespace

/// The bag's topics by name, and the check of a topic parameter against them.
class BagPlayer::BagTopics {
 public:
  BagTopics(const BagReader& reader, std::string who) : who_(std::move(who)) {
    for (const TopicInfo& t : reader.topics()) {
      topics_[t.topic] = t;
      listing_ += (listing_.empty() ? "" : ", ") + t.topic + " (" + t.type + ")";
    }
    if (listing_.empty()) listing_ = "no topics";
    if (const BagRecovery& r = reader.recovery(); r.recovered)
      listing_ +=
          " (those of its " + count_of(r.chunks, "whole chunk") + ": the bag " + r.cause + ")";
  }

  bool has(const std::string& topic) const { return topics_.count(topic) > 0; }

  /// The topic `key` names. @throws ConfigError on `key` if the bag has no
  /// such topic (listing those it has) or it is not of a type `kind` reads.
  const TopicInfo& check(const std::string& key, const std::string& topic, Kind kind,
                         const char* expected) const {
    const auto it = topics_.find(topic);
    if (it == topics_.end())
      throw ConfigError(
          key, who_ + key + " '" + topic + "': the bag has no such topic; it has: " + listing_);
    if (!accepts(kind, it->second.type))
      throw ConfigError(key, who_ + key + " '" + topic + "': the topic is " + it->second.type +
                                 ", expected " + expected);
    return it->second;
  }

 private:
  std::string who_, listing_;
  std::map<std::string, TopicInfo> topics_;
};

/// What plan_tracks() chose: the tracks read from one topic each, by topic,
/// and the two made of a pair of topics.
struct BagPlayer::Plan {
  std::map<std::string, std::vector<Track*>> by_topic;
  Track* joints = nullptr;
  Track* command = nullptr;
  std::string joints_reference, command_joints;  // their second topics
};

BagPlayer::BagPlayer() = default;
BagPlayer::~BagPlayer() = default;

void BagPlayer::describe(NodeSpec& s) {
  s.doc(
       "Replays a ROS 1 bag's topics as typed outputs, deterministically (sim mode): the bag is "
       "read at configure; at node time t each output publishes, in bag order, every message of "
       "its topic whose stamp minus the bag's origin (plus the output's latency; a scan: plus its "
       "duration) is at or before t, not yet published, restamped onto node time. A message "
       "stamped earlier than the previous one of its topic is dropped and counted "
       "(out_of_order). Outputs whose topic is empty are not played. The bag time of node time 0 "
       "is recorded exactly as the metrics bag_time_origin.sec and .nsec (`amflow export tum "
       "--stamps bag` writes the bag's stamps). A bag cut off mid-recording, or never closed, "
       "plays its whole chunks; a warning says what is lost (bag_lost_bytes, "
       "bag_lost_messages).")
      .default_rate(1000.0)
      .output<msgs::Imu>("imu", kOutputs[0].doc)
      .output<msgs::PointCloud>("lidar", kOutputs[1].doc)
      .output<msgs::Image>("camera", kOutputs[2].doc)
      .output<msgs::JointState>("joints", kOutputs[3].doc)
      .output<msgs::BaseState>("state", kOutputs[4].doc)
      .output<msgs::BaseState>("ground_truth", kOutputs[5].doc)
      .output<msgs::Pose>("pose", kOutputs[6].doc)
      .output<msgs::EePlan>("ee_plan", kOutputs[7].doc)
      .output<msgs::WholeBodyCommand>("command", kOutputs[8].doc);
  s.param("bag", "",
          "the bag (a file path; relative: to the pipeline's folder, then AMFLOW_DATA_PATH); "
          "e.g. --set nodes.replay.params.bag=RUN/run.bag");
  for (const OutputDef& o : kOutputs)
    s.param(std::string(o.name) + "_topic", "",
            std::string("bag topic played on `") + o.name + "` (" + o.ros_types +
                "); empty: not played (an error if `" + o.name + "` is connected)");
  for (const OutputDef& o : kOutputs)
    s.param(std::string(o.name) + "_latency", 0.0,
            std::string("`") + o.name +
                "` publishes each message this long after its stamp (a sensor's delivery "
                "latency: the simulator's motion capture has 0.01 s)")
        .unit("s")
        .range(0.0, 60.0);
  s.param("joints_reference_topic", "",
          "JointState topic of the servo references matched by stamp to joints_topic's; "
          "empty: <joints_topic>/reference if the bag has it, else none");
  s.param("command_joints_topic", "",
          "JointState topic of the command's joint references and gripper, matched by stamp to "
          "command_topic's wrenches; empty: <command_topic>/joints");
  s.param("start_offset", 0.0,
          "node time 0 is the first stamp among the played topics plus this; earlier messages "
          "are not played (before_start)")
      .unit("s")
      .range(0.0, 1e9);
  s.param("at_end", "stop",
          "after the bag's last message: stop publishing, or end the run (completed)")
      .choices({"stop", "end_run"});
  s.param("world_convention", "enu", "the bag's world frame: enu (REP 103) or ned")
      .choices({"enu", "ned"});
  s.param("body_convention", "flu", "the bag's body frames: flu (REP 103) or frd")
      .choices({"flu", "frd"});
  s.param("joint_names", "", "comma-separated joint names of the JointState topics; empty: any");
  s.param("gripper_joint_name", "gripper",
          "name of the gripper's entry in the command's joint references");
  s.param("lidar_duration", 0.0,
          "the time a scan covers, which PointCloud2 does not carry; 0: its last point's "
          "offset (sim_mujoco's: (points_per_scan - 1) / (lidar_rate * points_per_scan), "
          "0.099995 at its defaults)")
      .unit("s")
      .range(0.0, 10.0);
  s.param("cloud_timestamp_unit", "ns",
          "unit of an absolute float64 `timestamp` point field: ns (Livox) or s (Hesai)")
      .choices({"ns", "s"});
}

// configure() reads the bag once, in five steps: the options, the bag, the
// played outputs and their topics, the messages, and node time 0.
void BagPlayer::configure() {
  const ConvertOptions co = read_options();
  const std::unique_ptr<BagReader> reader = open_bag(co);
  report_recovery(reader->recovery());
  const BagTopics topics(*reader, who());
  const Plan plan = plan_tracks(topics);
  read_single_topics(*reader, plan);
  read_paired_topics(*reader, plan);
  place_on_node_time();
}

std::string BagPlayer::who() const { return "bag_player '" + name() + "': "; }

ConvertOptions BagPlayer::read_options() {
  const std::string bag_param = param<std::string>("bag");
  if (bag_param.empty())
    throw ConfigError(
        "bag", who() + "no bag given; set one: --set nodes." + name() + ".params.bag=RUN/run.bag");
  bag_path_ = context().resolve_path("bag");
  end_run_ = param<std::string>("at_end") == "end_run";

  ConvertOptions co;
  co.world_convention = param<std::string>("world_convention");
  co.body_convention = param<std::string>("body_convention");
  co.joint_names = split_names(param<std::string>("joint_names"));
  co.gripper_joint_name = param<std::string>("gripper_joint_name");
  co.cloud_timestamp_unit = param<std::string>("cloud_timestamp_unit");
  if (std::string why; !validate_options(co, nullptr, &why)) {
    std::string key;
    for (const char* k : {"joint_names", "gripper_joint_name"})
      if (why.find(k) != std::string::npos) key = k;
    throw ConfigError(key, who() + why);
  }
  return co;
}

std::unique_ptr<BagReader> BagPlayer::open_bag(const ConvertOptions& co) const {
  try {
    return std::make_unique<BagReader>(bag_path_, co);
  } catch (const std::exception& e) {
    throw ConfigError("bag", who() + "bag '" + bag_path_ + "': " + e.what());
  }
}

// A bag cut off mid-recording (or never closed) plays its whole chunks:
// say what is lost, once, and count it.
void BagPlayer::report_recovery(const BagRecovery& r) {
  const std::string p = name() + ".";
  set_metric(p + "bag_recovered", r.recovered ? 1.0 : 0.0);
  set_metric(p + "bag_lost_bytes", static_cast<double>(r.lost_bytes));
  set_metric(p + "bag_lost_messages", r.lost_messages_counted
                                          ? static_cast<double>(r.lost_messages)
                                          : std::numeric_limits<double>::quiet_NaN());
  if (!r.recovered) return;
  log().warn(
      "bag '", bag_path_, "' ", r.cause, ": playing its ", count_of(r.chunks, "whole chunk"), " (",
      count_of(r.messages, "message"), " on all topics); lost: ", r.lost(), " (counted in ", p,
      "bag_lost_bytes and ", p, "bag_lost_messages); `rosbag reindex` repairs its index, ",
      r.cut_after_chunk ? "of these chunks but the last (it drops a chunk whose next record is cut)"
                        : "of these same chunks");
}

std::unique_ptr<BagPlayer::Track> BagPlayer::make_track(std::size_t output_index) const {
  const OutputDef& o = kOutputs[output_index];
  auto make = [&]<class T>(std::type_identity<T>) -> std::unique_ptr<Track> {
    auto t = std::make_unique<TypedTrack<T>>();
    t->out = output<T>(o.name);
    return t;
  };
  switch (o.kind) {
    case Kind::kImu:
      return make(std::type_identity<msgs::Imu>{});
    case Kind::kCloud:
      return make(std::type_identity<msgs::PointCloud>{});
    case Kind::kImage:
      return make(std::type_identity<msgs::Image>{});
    case Kind::kJoints:
      return make(std::type_identity<msgs::JointState>{});
    case Kind::kBaseState:
      return make(std::type_identity<msgs::BaseState>{});
    case Kind::kPose:
      return make(std::type_identity<msgs::Pose>{});
    case Kind::kPlan:
      return make(std::type_identity<msgs::EePlan>{});
    case Kind::kCommand:
      return make(std::type_identity<msgs::WholeBodyCommand>{});
  }
  return nullptr;
}

// The played outputs: connected, with a topic; the joints' and the
// command's companion topics are checked even when they are not played.
BagPlayer::Plan BagPlayer::plan_tracks(const BagTopics& topics) {
  Plan plan;
  for (std::size_t i = 0; i < std::size(kOutputs); ++i) {
    const OutputDef& o = kOutputs[i];
    const std::string key = std::string(o.name) + "_topic";
    const std::string topic = param<std::string>(key);
    std::unique_ptr<Track> t = make_track(i);
    const bool connected = t->connected();
    if (topic.empty()) {
      if (connected)
        throw ConfigError(key, who() + "output '" + std::string(o.name) + "' is connected but " +
                                   key + " is empty: name the bag topic it plays");
      continue;
    }
    const TopicInfo& info = topics.check(key, topic, o.kind, o.ros_types);
    if (o.kind == Kind::kJoints) plan.joints_reference = joints_reference_topic(topics, topic);
    if (o.kind == Kind::kCommand) plan.command_joints = command_joints_topic(topics, topic);
    if (!connected) {
      log().info(key, " '", topic, "': output '", o.name, "' is not connected; not played");
      continue;
    }
    t->output = o.name;
    t->key = key;
    t->topic = topic;
    t->type = info.type;
    t->latency = param<double>(std::string(o.name) + "_latency");
    if (o.kind == Kind::kJoints)
      plan.joints = t.get();
    else if (o.kind == Kind::kCommand)
      plan.command = t.get();
    else
      plan.by_topic[topic].push_back(t.get());
    tracks_.push_back(std::move(t));
  }
  return plan;
}

std::string BagPlayer::joints_reference_topic(const BagTopics& topics,
                                              const std::string& joints_topic) const {
  const std::string key = "joints_reference_topic";
  const std::string ref = param<std::string>(key);
  if (!ref.empty()) {
    topics.check(key, ref, Kind::kJoints, "sensor_msgs/JointState");
    return ref;
  }
  return topics.has(joints_topic + "/reference") ? joints_topic + "/reference" : "";
}

std::string BagPlayer::command_joints_topic(const BagTopics& topics,
                                            const std::string& command_topic) const {
  const std::string key = "command_joints_topic";
  std::string joints = param<std::string>(key);
  if (joints.empty()) joints = command_topic + "/joints";
  topics.check(key, joints, Kind::kJoints, "sensor_msgs/JointState");
  return joints;
}

// The single-topic outputs in one pass in record order; a message that does
// not convert is skipped and counted.
void BagPlayer::read_single_topics(const BagReader& reader, const Plan& plan) {
  std::vector<std::string> names;
  for (const auto& [topic, ts] : plan.by_topic) names.push_back(topic);
  if (names.empty()) return;
  PayloadSink sink{param<double>("lidar_duration")};
  try {
    reader.for_each(
        names,
        [&](const BagMessage& m) {
          for (Track* t : plan.by_topic.at(m.topic)) sink.add(t, m.payload);
        },
        [&](const std::string& topic, std::int64_t record_ns, const std::string& why) {
          if (conversion_errors_++ == 0)
            log().warn("topic '", topic, "': the message recorded at ", seconds(record_ns),
                       " does not convert; skipped (counted in conversion_errors): ", why);
        });
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError("bag", who() + "bag '" + bag_path_ + "': " + e.what());
  }
  if (sink.timeless_clouds > 0)
    log().warn(sink.timeless_clouds,
               " scans have no per-point time field (t, offset_time, timestamp, time): their "
               "offsets are 0, no undistortion is possible");
  cloud_points_dropped_ = sink.dropped_points;
}

// The outputs made of two topics matched by stamp: joint states with their
// references, wrenches with their joint references.
void BagPlayer::read_paired_topics(const BagReader& reader, const Plan& plan) const {
  auto fail = [&](const std::string& key, const std::string& topic, const std::exception& e) {
    throw ConfigError(key, who() + key + " '" + topic + "': " + e.what());
  };
  if (plan.joints) {
    try {
      auto* tt = static_cast<TypedTrack<msgs::JointState>*>(plan.joints);
      for (const auto& d : reader.read_joint_states(plan.joints->topic, plan.joints_reference))
        tt->add(from_plain(d));
    } catch (const std::exception& e) {
      fail("joints_topic", plan.joints->topic, e);
    }
  }
  if (plan.command) {
    try {
      auto* tt = static_cast<TypedTrack<msgs::WholeBodyCommand>*>(plan.command);
      for (const auto& d :
           reader.read_whole_body_commands(plan.command->topic, plan.command_joints))
        tt->add(from_plain(d));
    } catch (const std::exception& e) {
      fail("command_topic", plan.command->topic, e);
    }
  }
}

// Node time 0: the first stamp among the played topics, plus start_offset.
void BagPlayer::place_on_node_time() {
  std::int64_t first = std::numeric_limits<std::int64_t>::max();
  for (const auto& t : tracks_)
    if (t->size() > 0) first = std::min(first, t->first_stamp());
  if (first == std::numeric_limits<std::int64_t>::max()) first = 0;
  origin_ns_ = first + static_cast<std::int64_t>(std::llround(param<double>("start_offset") * 1e9));
  // The bag's stamps are node time plus this (`amflow export tum --stamps
  // bag`): whole seconds and ns, each exact in a double, as ROS time is.
  const std::string p = name() + ".";
  set_metric(p + "bag_time_origin.sec", static_cast<double>(floor_div(origin_ns_, 1000000000)));
  set_metric(p + "bag_time_origin.nsec",
             static_cast<double>(origin_ns_ - floor_div(origin_ns_, 1000000000) * 1000000000));
  last_due_ns_ = 0;
  std::string summary;
  for (const auto& t : tracks_) {
    t->finish(origin_ns_);
    if (!t->due.empty()) last_due_ns_ = std::max(last_due_ns_, t->due.back());
    summary += (summary.empty() ? "" : ", ") + t->output + " <- " + t->topic + " (" +
               std::to_string(t->due.size()) + ")";
    if (t->out_of_order > 0)
      log().warn(t->key, " '", t->topic, "': ", t->out_of_order,
                 " messages stamped before the previous one of the topic were dropped (the "
                 "first at ",
                 seconds(t->first_ooo_ns), ", after ", seconds(t->first_ooo_prev_ns), ")");
  }
  log().info("bag ", bag_path_, ": node time 0 = bag time ", exact_seconds(origin_ns_),
             ", last message at ", seconds(last_due_ns_), "; ",
             summary.empty() ? "nothing played" : summary);
}

void BagPlayer::step(Time now) {
  if (ended_) return;
  bool left = false;
  for (auto& t : tracks_) {
    while (t->next < t->due.size() && t->due[t->next] <= now.ns) {
      t->publish(t->next++);
      ++t->published;
    }
    left = left || t->next < t->due.size();
  }
  if (left) return;
  ended_ = true;
  log().info("end of bag ", bag_path_, " at t = ", now.seconds(), " s");
  if (end_run_) end_run("bag_player " + name() + ": end of bag " + bag_path_);
}

void BagPlayer::stop() {
  const std::string p = name() + ".";
  std::uint64_t before = 0;
  for (const auto& t : tracks_) {
    set_metric(p + "messages." + t->output, static_cast<double>(t->published));
    set_metric(p + "out_of_order." + t->output, static_cast<double>(t->out_of_order));
    before += t->before_start;
  }
  set_metric(p + "conversion_errors", static_cast<double>(conversion_errors_));
  set_metric(p + "before_start", static_cast<double>(before));
  set_metric(p + "cloud_points_dropped", static_cast<double>(cloud_points_dropped_));
  set_metric(p + "end_of_bag", ended_ ? 1.0 : 0.0);
}

}  // namespace amflow::ros_bridge
