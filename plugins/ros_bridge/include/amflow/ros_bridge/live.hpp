#pragma once
/// @file
/// Live ROS 1 topics for amflow's messages: publishers and subscribers of the
/// plain mirrors in types.hpp, through roscpp (C++17; this header includes
/// neither ROS nor the SDK, so C++20 nodes use it).
///
/// One process is one ROS node: connect() initialises roscpp once (the name
/// made unique, no SIGINT handler: amflow keeps Ctrl-C) and starts one
/// callback thread. Subscribers convert on that thread into a bounded queue
/// that the owner drains with poll(); publishers convert and publish on the
/// caller's thread, keeping their ROS message and its buffers between
/// messages.
///
/// Stamps: a message's amflow stamp plus the epoch (set_epoch_ns()) is its
/// ROS header stamp, and a received ROS stamp minus the epoch is its amflow
/// stamp; the bridge's nodes set the epoch to the wall clock at the run's
/// start in realtime mode, so two processes on one machine agree on times.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge {

struct MasterOptions {
  std::string node_name = "amflow";  ///< ROS node name; a unique suffix is added
  double timeout_s = 5.0;            ///< how long to wait for the master
};

/// Connects this process to the ROS master (ROS_MASTER_URI, else
/// http://localhost:11311) the first time, waiting at most timeout_s; later
/// calls only check that the master still answers. Every later call to the
/// master (advertise, subscribe) also gives up after timeout_s instead of
/// retrying for ever. @throws std::runtime_error naming the URI and what to
/// do when no master answers.
void connect(const MasterOptions& options);
/// The master's URI this process uses (connect() first).
std::string master_uri();
/// Whether connect() succeeded in this process.
bool connected();
/// The wall clock (ROS time in realtime) in ns since 1970.
std::int64_t wall_now_ns();
/// True if `topic` is a valid ROS graph resource name; else `why` says why.
bool valid_topic(const std::string& topic, std::string* why);

/// A message kind on the wire. One plain type can go out as more than one
/// ROS type (an image, raw or compressed), or on two topics (a command, a
/// joint state with its references).
enum class WireKind {
  kImu,              ///< ImuData: sensor_msgs/Imu
  kCloud,            ///< CloudData: sensor_msgs/PointCloud2
  kImage,            ///< ImageData: sensor_msgs/Image
  kCompressedImage,  ///< ImageData: sensor_msgs/CompressedImage
  kJointState,       ///< JointStateData: sensor_msgs/JointState (+ references on topic2)
  kPose,             ///< PoseData: geometry_msgs/PoseStamped
  kOdometry,         ///< BaseStateData: nav_msgs/Odometry (+ tf when `tf`)
  kPath,             ///< EePlanData: nav_msgs/Path
  kCommand,          ///< WholeBodyCommandData: WrenchStamped on topic + JointState on topic2
};
/// The ROS type name of `kind` on its first topic ("sensor_msgs/Imu").
const char* ros_type_name(WireKind kind);

struct TopicOptions {
  std::string topic;   ///< the ROS topic
  std::string topic2;  ///< the second topic of two-topic kinds (empty: none, where optional)
  int queue_size = 10;
  bool latch = false;  ///< publishers: latch the last message
  bool tf = false;     ///< kOdometry publishers: also the base transform on /tf
};

/// What one publisher or subscriber has done.
struct TopicStats {
  std::uint64_t messages = 0;           ///< published / received and queued
  std::uint64_t dropped = 0;            ///< subscribers: dropped from a full queue (oldest first)
  std::uint64_t conversion_errors = 0;  ///< did not convert (the first reason in last_error)
  std::uint64_t unpaired = 0;  ///< two-topic kinds: a half that never met its other half
  std::string first_error;
  int peers = 0;  ///< publishers: current subscribers; subscribers: current publishers
};

/// Publishes plain messages of type T (ImuData, CloudData, ImageData,
/// JointStateData, PoseData, BaseStateData, EePlanData, WholeBodyCommandData)
/// as `kind` on a live topic.
template <class T>
class Publisher {
 public:
  /// Validates the options and topics and advertises. connect() first.
  /// @throws std::invalid_argument naming the option or topic that cannot be
  /// honoured; std::runtime_error if the master refuses.
  Publisher(WireKind kind, const TopicOptions& topic, const ConvertOptions& options);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  /// Sets the epoch added to stamps (before the first publish).
  void set_epoch_ns(std::int64_t epoch_ns);
  /// Converts and publishes; false (and `why`, counted) if it does not convert.
  bool publish(const T& msg, std::string* why);
  TopicStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Subscribes to a live topic of `kind` and queues its messages as T.
template <class T>
class Subscriber {
 public:
  /// Validates the options and topics; subscribes only at start().
  /// @throws std::invalid_argument naming the option or topic.
  Subscriber(WireKind kind, const TopicOptions& topic, const ConvertOptions& options);
  ~Subscriber();
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;
  /// Subscribes; received stamps minus `epoch_ns` are the messages' stamps.
  void start(std::int64_t epoch_ns);
  /// Moves the oldest queued message into `out`; false if none.
  bool poll(T* out);
  /// As poll(), waiting at most `timeout_s` for a message.
  bool wait(T* out, double timeout_s);
  TopicStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Publishes rosgraph_msgs/Clock on /clock (latched off, queue 1).
class ClockPublisher {
 public:
  ClockPublisher();
  ~ClockPublisher();
  ClockPublisher(const ClockPublisher&) = delete;
  ClockPublisher& operator=(const ClockPublisher&) = delete;
  void publish(std::int64_t ros_time_ns);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow::ros_bridge
