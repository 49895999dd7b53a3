#pragma once
/// @file
/// A run recorded as a ROS 1 bag (`amflow run --bag`, docs/ros.md "Recording
/// a run as a bag"): the chosen outputs, with their full data (pixels,
/// points), as the ROS types of ros_bridge, in RUN/run.bag.
///
/// Taps receive the messages on the publishing node's thread and only queue
/// references; a sender thread converts them to ros_bridge's plain structs
/// and streams them (amflow/ros_bridge/wire.hpp) to a writer process,
/// amflow-bag-writer, which writes the bag with rosbag's C++ API. ROS stays
/// out of amflow's process (its headers are not C++20), and the bag survives
/// amflow: a writer that reads EOF closes it, so a crashed or killed run
/// still leaves a valid bag of its messages up to then.
///
/// The queue is bounded (kQueueBytes, kQueueMessages). In realtime mode a
/// message that does not fit is dropped and counted; in sim mode the
/// publisher waits for room (every message is kept: sim time does not care),
/// but at most kStallSeconds: a writer that stalls longer is an error, and
/// the rest is dropped and counted, so the run never hangs on its bag.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "amflow/sink.hpp"

namespace amflow {

/// One output of the bag and its topics.
struct BagOutput {
  std::size_t output = 0;             ///< index in SinkContext::outputs()
  std::string name;                   ///< "node.output"
  const MessageType* type = nullptr;  ///< the output's amflow type
  std::string topic;                  ///< "/node/output"
  std::string ros_type;               ///< e.g. "sensor_msgs/Imu"
  /// JointState: the references' topic; WholeBodyCommand: the joint
  /// references' topic ("/node/output/joints"); otherwise empty.
  std::string topic2;
  /// BaseState: the child frame of its transform on /tf ("base_link" for a
  /// `ground_truth` output, "base_link_<node>" for others); otherwise empty.
  std::string tf_child;
};

/// A fixed transform of the bag's /tf_static: a sensor's mount on the base.
struct BagStaticTransform {
  std::string parent, child;
  std::array<double, 3> translation{};         ///< m, in the parent frame
  std::array<double, 4> rotation{1, 0, 0, 0};  ///< parent_R_child, w x y z
  std::string source;                          ///< where it came from (for the log)
};

/// The mounts the pipeline knows: a node with 3-vector parameters
/// `lidar_translation` and `lidar_rpy` (the LIO's LiDAR-IMU extrinsic, the
/// base frame being the IMU's) gives base_link -> lidar_link, so that a
/// viewer shows the scans in the world. The first such node counts.
std::vector<BagStaticTransform> bag_static_transforms(const SinkContext& ctx);

/// What the writer reported at the end.
struct BagStats {
  std::uint64_t messages = 0;  ///< queued and written
  std::uint64_t dropped = 0;   ///< realtime mode (or a stalled writer): not written
  std::uint64_t bytes = 0;     ///< the bag file's size
  double write_seconds = 0;    ///< in the writer process
  std::uint64_t skipped = 0;   ///< did not convert (e.g. an image whose bytes miss its size)
  std::string skip_reason;     ///< the first skipped message's error
  std::map<std::string, std::uint64_t> per_topic;  ///< messages per output topic
};

/// The bag's outputs: `names` ("node.output", as in `record:`), or, when
/// empty, the pipeline's `record:` outputs plus every Imu, PointCloud, Image,
/// JointState and Pose output that feeds a node (the sensors, motion capture
/// included, so that a bag replays what the estimators ate: run.db keeps an
/// image's size, not its pixels). Outputs of a type without a ROS mapping
/// (TaskStatus, scalars) are left out and named in `*skipped` (a name given
/// in `names` of such a type is an error). @throws std::invalid_argument for
/// an unknown node or output, or an unmapped type named in `names`.
std::vector<BagOutput> bag_outputs(const std::vector<SinkOutput>& outputs,
                                   const std::vector<std::string>& names,
                                   std::vector<std::string>* skipped);

class BagRecorder {
 public:
  static constexpr std::size_t kQueueBytes = 256u << 20;
  static constexpr std::size_t kQueueMessages = 16384;
  static constexpr double kStallSeconds = 10.0;

  /// Starts the writer process, which creates `file` (as `file`.active until
  /// it closes it). `compression`: "none", "lz4" or "bz2".
  /// @throws std::runtime_error if the writer is missing, cannot create the
  /// file, or does not answer; std::invalid_argument for a bad compression.
  BagRecorder(std::vector<BagOutput> outputs, std::filesystem::path file,
              const std::string& compression, bool realtime,
              const std::vector<BagStaticTransform>& statics = {});
  /// Ends the stream if finish() was not called: the writer closes the bag.
  ~BagRecorder();
  BagRecorder(const BagRecorder&) = delete;
  BagRecorder& operator=(const BagRecorder&) = delete;

  const std::vector<BagOutput>& outputs() const;
  /// A message of output `i` of outputs(), on the publisher's thread: queued
  /// (see the file comment for a full queue).
  void on_message(std::size_t i, std::shared_ptr<const void> msg);
  /// Sends what is queued and the end record, and waits for the writer to
  /// close the bag. @throws std::runtime_error if writing failed (the bag
  /// written up to the failure is kept).
  BagStats finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow
