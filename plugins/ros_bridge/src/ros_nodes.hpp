#pragma once
// The live bridge's nodes: `ros_source` subscribes to ROS topics and
// publishes amflow messages, `ros_sink` publishes amflow messages on ROS
// topics (docs/ros.md, "Live topics"). Both have one fixed, typed port per
// kind of message (as a ROS driver has its topics); only connected ports
// touch ROS.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "amflow/msgs/all.hpp"
#include "amflow/node.hpp"
#include "amflow/ros_bridge/live.hpp"

namespace amflow::ros_bridge {

/// One port of the bridge: its name, message, ROS kind and default topics.
struct PortDef {
  const char* name;
  const char* topic;   ///< default of `<name>_topic`
  const char* topic2;  ///< default of the second topic's param, or nullptr if the kind has none
  const char* topic2_param;
  const char* doc;
};
inline constexpr int kPortCount = 9;
/// imu, lidar, camera, joints, state, ground_truth, pose, ee_plan, command.
extern const std::array<PortDef, kPortCount> kPorts;

/// The parameters both nodes share: the master, the frames and conventions,
/// the time base.
void describe_common(NodeSpec& s);

class RosSource final : public Node {
 public:
  static void describe(NodeSpec& s);
  RosSource();
  ~RosSource() override;
  void configure() override;
  void start() override;
  void step(Time now) override;
  void stop() override;

 struct Port;  // one subscribed output (ros_nodes.cpp)

 private:
  std::array<std::unique_ptr<Port>, kPortCount> ports_;
  bool wall_ = true;
  std::int64_t epoch_ = 0;
  bool have_epoch_ = false;
  double silence_ = 0.0;
  Time last_message_{-1};
  bool ended_ = false;
};

class RosSink final : public Node {
 public:
  static void describe(NodeSpec& s);
  RosSink();
  ~RosSink() override;
  void configure() override;
  void start() override;
  void step(Time now) override;
  void stop() override;

 struct Port;  // one published input (ros_nodes.cpp)

 private:
  std::array<std::unique_ptr<Port>, kPortCount> ports_;
  std::unique_ptr<ClockPublisher> clock_;
  bool wall_ = true;
  std::int64_t epoch_ = 0;
  bool have_epoch_ = false;
};

}  // namespace amflow::ros_bridge
