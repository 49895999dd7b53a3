#include "bag_recorder.hpp"

#include <sys/wait.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <variant>

#include "amflow/internal/writer_process.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/ros_bridge/amflow_adapter.hpp"
#include "amflow/ros_bridge/wire.hpp"

namespace amflow {

namespace fs = std::filesystem;
namespace wire = ros_bridge::wire;

namespace {

struct Mapping {
  std::string_view amflow_type;
  wire::Payload payload;
  const char* ros_type;
};

constexpr Mapping kMappings[] = {
    {msgs::Imu::kTypeName, wire::Payload::kImu, "sensor_msgs/Imu"},
    {msgs::PointCloud::kTypeName, wire::Payload::kCloud, "sensor_msgs/PointCloud2"},
    {msgs::Image::kTypeName, wire::Payload::kImage, "sensor_msgs/Image"},
    {msgs::JointState::kTypeName, wire::Payload::kJointState, "sensor_msgs/JointState"},
    {msgs::Pose::kTypeName, wire::Payload::kPose, "geometry_msgs/PoseStamped"},
    {msgs::BaseState::kTypeName, wire::Payload::kBaseState, "nav_msgs/Odometry"},
    {msgs::EePlan::kTypeName, wire::Payload::kEePlan, "nav_msgs/Path"},
    {msgs::WholeBodyCommand::kTypeName, wire::Payload::kCommand, "geometry_msgs/WrenchStamped"},
};

const Mapping* mapping_of(std::string_view type) {
  for (const Mapping& m : kMappings)
    if (m.amflow_type == type) return &m;
  return nullptr;
}

// A ROS graph name for an amflow name: [A-Za-z0-9_], not starting with a digit.
std::string ros_name(const std::string& s) {
  std::string o;
  for (const char c : s)
    o.push_back(std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_');
  if (o.empty() || std::isdigit(static_cast<unsigned char>(o[0]))) o.insert(o.begin(), 'n');
  return o;
}

BagOutput make_output(const std::vector<SinkOutput>& outs, std::size_t index, const Mapping& m) {
  const SinkOutput& so = outs[index];
  const std::string& port = so.port;
  BagOutput o;
  o.output = index;
  o.name = so.topic();
  o.type = so.type;
  o.topic = "/" + ros_name(so.node) + "/" + ros_name(port);
  o.ros_type = m.ros_type;
  if (m.payload == wire::Payload::kJointState) o.topic2 = o.topic + "/reference";
  if (m.payload == wire::Payload::kCommand) o.topic2 = o.topic + "/joints";
  if (m.payload == wire::Payload::kBaseState)
    o.tf_child = port == "ground_truth" ? "base_link" : "base_link_" + ros_name(so.node);
  return o;
}

// The message's approximate size in the queue, bytes.
std::size_t queued_bytes(wire::Payload p, const void* msg) {
  switch (p) {
    case wire::Payload::kCloud:
      return static_cast<const msgs::PointCloud*>(msg)->points.size() * sizeof(msgs::Point) + 64;
    case wire::Payload::kImage:
      return static_cast<const msgs::Image*>(msg)->data.size() + 64;
    case wire::Payload::kEePlan:
      return static_cast<const msgs::EePlan*>(msg)->waypoints.size() * sizeof(msgs::EeWaypoint);
    default:
      return 256;
  }
}

}  // namespace

std::vector<BagOutput> bag_outputs(const std::vector<SinkOutput>& outs,
                                   const std::vector<std::string>& names,
                                   std::vector<std::string>* skipped) {
  std::vector<BagOutput> out;
  auto have = [&](std::size_t index) {
    for (const auto& o : out)
      if (o.output == index) return true;
    return false;
  };
  if (!names.empty()) {
    for (const std::string& name : names) {
      const auto dot = name.find('.');
      if (dot == std::string::npos)
        throw std::invalid_argument("--bag-topics: '" + name + "' is not NODE.OUTPUT");
      const std::string node = name.substr(0, dot), port = name.substr(dot + 1);
      std::vector<std::string> ports;  // the node's outputs in its own order
      bool node_found = false;
      std::size_t index = outs.size();
      for (std::size_t i = 0; i < outs.size(); ++i) {
        if (outs[i].node != node) continue;
        node_found = true;
        if (outs[i].port == port) index = i;
        if (ports.size() <= outs[i].port_index) ports.resize(outs[i].port_index + 1);
        ports[outs[i].port_index] = outs[i].port;
      }
      std::string list;
      for (const std::string& p : ports) list += (list.empty() ? "" : ", ") + p;
      if (!node_found) throw std::invalid_argument("--bag-topics: no node '" + node + "'");
      if (index == outs.size())
        throw std::invalid_argument("--bag-topics: node '" + node + "' has no output '" + port +
                                    "' (outputs: " + list + ")");
      const MessageType& t = *outs[index].type;
      const Mapping* m = mapping_of(t.name);
      if (!m)
        throw std::invalid_argument("--bag-topics: " + name + " is " + std::string(t.name) +
                                    ", which has no ROS type in ros_bridge (docs/ros.md)");
      if (!have(index)) out.push_back(make_output(outs, index, *m));
    }
    return out;
  }
  // The recorded outputs (outputs() lists them first, in the order of
  // record:), then the sensors that feed a node.
  for (std::size_t i = 0; i < outs.size(); ++i) {
    const SinkOutput& o = outs[i];
    if (!o.recorded && !o.feeds_node) continue;
    const Mapping* m = mapping_of(o.type->name);
    if (!o.recorded &&
        (!m || (m->payload != wire::Payload::kImu && m->payload != wire::Payload::kCloud &&
                m->payload != wire::Payload::kImage && m->payload != wire::Payload::kJointState &&
                m->payload != wire::Payload::kPose)))
      continue;
    if (!m) {
      if (skipped) skipped->push_back(o.topic() + " (" + std::string(o.type->name) + ")");
      continue;
    }
    if (!have(i)) out.push_back(make_output(outs, i, *m));
  }
  return out;
}

std::vector<BagStaticTransform> bag_static_transforms(const SinkContext& ctx) {
  std::vector<std::string> nodes;
  for (const SinkOutput& o : ctx.outputs())
    if (std::find(nodes.begin(), nodes.end(), o.node) == nodes.end()) nodes.push_back(o.node);
  for (const std::string& n : nodes) {
    const ParamValue* t = ctx.node_param(n, "lidar_translation");
    const ParamValue* r = ctx.node_param(n, "lidar_rpy");
    if (!t || !r) continue;
    const auto* tv = std::get_if<std::vector<double>>(t);
    const auto* rv = std::get_if<std::vector<double>>(r);
    if (!tv || !rv || tv->size() != 3 || rv->size() != 3) continue;
    // ZYX: R = Rz(yaw) Ry(pitch) Rx(roll), as the LIO reads it.
    const Eigen::Quaterniond q = Eigen::AngleAxisd((*rv)[2], Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd((*rv)[1], Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd((*rv)[0], Eigen::Vector3d::UnitX());
    BagStaticTransform x;
    x.parent = "base_link";
    x.child = "lidar_link";
    x.translation = {(*tv)[0], (*tv)[1], (*tv)[2]};
    x.rotation = {q.w(), q.x(), q.y(), q.z()};
    x.source = "nodes." + n + ".params.lidar_translation, lidar_rpy";
    return {x};
  }
  return {};
}

struct BagRecorder::Impl {
  struct Item {
    std::uint32_t id = 0;
    std::shared_ptr<const void> msg;
    std::size_t bytes = 0;
  };

  std::vector<BagOutput> outputs;
  std::vector<wire::Payload> payloads;
  fs::path file;
  bool realtime = false;
  detail::WriterProcess child;

  std::mutex m;
  std::condition_variable cv;
  std::deque<Item> queue;
  std::size_t queue_bytes = 0;
  bool closing = false;
  std::string error;
  std::uint64_t queued = 0, dropped = 0;
  std::thread sender;
  std::vector<std::uint8_t> buf;  // sender thread only

  bool full(std::size_t bytes) const {
    return !queue.empty() && (queue.size() >= kQueueMessages || queue_bytes + bytes > kQueueBytes);
  }

  void on_message(std::uint32_t id, std::shared_ptr<const void>&& msg) {
    const std::size_t bytes = queued_bytes(payloads[id], msg.get());
    std::unique_lock lock(m);
    if (!error.empty() || closing) {
      ++dropped;
      return;
    }
    if (full(bytes)) {
      if (realtime) {
        ++dropped;
        return;
      }
      const auto limit = std::chrono::duration<double>(kStallSeconds);
      if (!cv.wait_for(lock, limit, [&] { return !full(bytes) || !error.empty(); })) {
        error = "the bag writer stalled: no room in the queue for " +
                std::to_string(kStallSeconds) + " s";
        ++dropped;
        cv.notify_all();
        return;
      }
      if (!error.empty()) {
        ++dropped;
        return;
      }
    }
    queue.push_back({id, std::move(msg), bytes});
    queue_bytes += bytes;
    ++queued;
    cv.notify_all();
  }

  void encode(const Item& it) {
    using ros_bridge::to_plain;
    const void* p = it.msg.get();
    switch (payloads[it.id]) {
      case wire::Payload::kImu:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::Imu*>(p)));
        break;
      case wire::Payload::kCloud:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::PointCloud*>(p)));
        break;
      case wire::Payload::kImage:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::Image*>(p)));
        break;
      case wire::Payload::kJointState:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::JointState*>(p)));
        break;
      case wire::Payload::kPose:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::Pose*>(p)));
        break;
      case wire::Payload::kBaseState:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::BaseState*>(p)));
        break;
      case wire::Payload::kEePlan:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::EePlan*>(p)));
        break;
      case wire::Payload::kCommand:
        wire::append_message(buf, it.id, to_plain(*static_cast<const msgs::WholeBodyCommand*>(p)));
        break;
    }
  }

  void run_sender() {
    for (;;) {
      Item it;
      {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return !queue.empty() || closing; });
        if (queue.empty()) break;
        it = std::move(queue.front());
        queue.pop_front();
        queue_bytes -= it.bytes;
        cv.notify_all();
      }
      buf.clear();
      try {
        encode(it);
        it.msg.reset();
        if (!child.send_all(buf.data(), buf.size()))
          throw std::runtime_error("the bag writer process stopped reading");
      } catch (const std::exception& e) {
        std::lock_guard lock(m);
        error = e.what();
        dropped += queue.size() + 1;
        queue.clear();
        queue_bytes = 0;
        cv.notify_all();
        return;
      }
    }
  }

  void stop_sender() {
    {
      std::lock_guard lock(m);
      closing = true;
      cv.notify_all();
    }
    if (sender.joinable()) sender.join();
  }
};

BagRecorder::BagRecorder(std::vector<BagOutput> outputs, fs::path file,
                         const std::string& compression, bool realtime,
                         const std::vector<BagStaticTransform>& statics)
    : impl_(std::make_unique<Impl>()) {
  Impl& i = *impl_;
  wire::OpenRecord open;
  if (compression == "none")
    open.compression = 0;
  else if (compression == "lz4")
    open.compression = 1;
  else if (compression == "bz2")
    open.compression = 2;
  else
    throw std::invalid_argument("--bag-compression: '" + compression +
                                "' is not one of none, lz4, bz2");
  i.outputs = std::move(outputs);
  i.file = std::move(file);
  i.realtime = realtime;
  open.path = fs::absolute(i.file).string();
  i.child.start(detail::writer_exe("AMFLOW_BAG_WRITER", "amflow-bag-writer"), {}, "the bag writer",
                "build the amflow_bag_writer target");
  std::vector<std::uint8_t> head(std::begin(wire::kMagic), std::end(wire::kMagic));
  wire::append_record(head, wire::Kind::kOpen, open);
  for (std::size_t k = 0; k < i.outputs.size(); ++k) {
    const BagOutput& o = i.outputs[k];
    const Mapping* m = o.type ? mapping_of(o.type->name) : nullptr;
    if (!m) throw std::invalid_argument("bag output " + o.name + ": no ROS type");
    const auto id = static_cast<std::uint32_t>(k);
    i.payloads.push_back(m->payload);
    wire::append_record(head, wire::Kind::kTopic,
                        wire::TopicRecord{id, m->payload, o.topic, o.topic2, o.tf_child});
  }
  for (const BagStaticTransform& x : statics) {
    ros_bridge::TransformData t;
    t.parent_frame = x.parent;
    t.child_frame = x.child;
    t.translation = x.translation;
    t.rotation = {x.rotation[0], x.rotation[1], x.rotation[2], x.rotation[3]};
    wire::append_record(head, wire::Kind::kStatic, t);
  }
  // The bag is created before the run starts: a folder that is not
  // writable is an error now, not after the run.
  std::string line;
  bool timed_out = false;
  const bool sent = i.child.send_all(head.data(), head.size());
  const bool answered = i.child.read_line(10000, &line, &timed_out);
  const auto reply = nlohmann::json::parse(line, nullptr, false);
  if (answered && reply.is_object() && reply.contains("ready")) {
    if (!sent) throw std::runtime_error("bag " + i.file.string() + ": the writer stopped reading");
    i.sender = std::thread([&i] { i.run_sender(); });
    return;
  }
  if (reply.is_object() && reply.contains("error"))
    throw std::runtime_error("bag " + i.file.string() + ": " + reply["error"].get<std::string>());
  if (timed_out) {
    i.child.abort();
    throw std::runtime_error("bag " + i.file.string() +
                             ": the bag writer did not answer within 10 s");
  }
  int st = 0;
  const std::string rest = i.child.wait(&st);
  throw std::runtime_error("bag " + i.file.string() + ": the bag writer process failed (" +
                           detail::child_status(st) + ")" + (line.empty() ? "" : ": " + line) +
                           rest);
}

BagRecorder::~BagRecorder() {
  if (!impl_) return;
  impl_->stop_sender();
  // No end record: the writer reads EOF and closes the bag (the messages so
  // far stay), as when amflow is killed.
  int st = 0;
  if (impl_->child.pid > 0) impl_->child.wait(&st);
}

const std::vector<BagOutput>& BagRecorder::outputs() const { return impl_->outputs; }
void BagRecorder::on_message(std::size_t i, std::shared_ptr<const void> msg) {
  impl_->on_message(static_cast<std::uint32_t>(i), std::move(msg));
}

BagStats BagRecorder::finish() {
  Impl& i = *impl_;
  i.stop_sender();
  if (i.error.empty()) {
    std::vector<std::uint8_t> end;
    wire::append_end(end);
    if (!i.child.send_all(end.data(), end.size()))
      i.error = "the bag writer process stopped reading";
  }
  int st = 0;
  const std::string out = i.child.wait(&st);
  // The last JSON line is the writer's summary (or its error).
  nlohmann::json r;
  std::size_t from = 0;
  while (from < out.size()) {
    std::size_t nl = out.find('\n', from);
    if (nl == std::string::npos) nl = out.size();
    auto j = nlohmann::json::parse(out.substr(from, nl - from), nullptr, false);
    if (j.is_object()) r = std::move(j);
    from = nl + 1;
  }
  const std::string where = "bag " + i.file.string() + ": ";
  if (r.is_object() && r.contains("error"))
    throw std::runtime_error(where + r["error"].get<std::string>() +
                             (i.error.empty() ? "" : " (" + i.error + ")"));
  if (r.is_object() && r.contains("signal") && r.contains("messages"))
    throw std::runtime_error(
        where + "the bag writer was stopped by " + r["signal"].get<std::string>() + " after " +
        std::to_string(r["messages"].get<std::uint64_t>()) + " messages; the bag holds them (" +
        std::to_string(i.dropped) + " messages not written)");
  if (!i.error.empty()) throw std::runtime_error(where + i.error);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0 || !r.is_object() || !r.contains("messages"))
    throw std::runtime_error(where + "the bag writer process failed (" + detail::child_status(st) +
                             ")");
  BagStats s;
  s.messages = r["messages"].get<std::uint64_t>();
  s.bytes = r["bytes"].get<std::uint64_t>();
  s.write_seconds = r["seconds"].get<double>();
  for (const auto& [k, v] : r["topics"].items()) s.per_topic[k] = v.get<std::uint64_t>();
  s.dropped = i.dropped;
  if (r.contains("skipped")) s.skipped = r["skipped"].get<std::uint64_t>();
  if (r.contains("skip_reason")) s.skip_reason = r["skip_reason"].get<std::string>();
  return s;
}

}  // namespace amflow
