#pragma once
/// @file
/// ROS 1 bags of amflow's messages, through rosbag's C++ API (no roscore).
/// C++17 with no ROS include: C++20 code (nodes, tests) uses it directly.
///
/// Errors: every failure (a file that cannot be opened or is not a bag, a
/// bag cut off before its first whole chunk, a topic the bag does not have, a
/// topic of another type, a message that does not convert) throws
/// std::runtime_error naming the file, the topic and the expected and actual
/// types; rosbag's own exceptions never escape. A bag cut off later, or never
/// closed, is read as its whole chunks (BagRecovery). Options are validated
/// in the constructors (std::invalid_argument).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge {

/// A geometry_msgs/WrenchStamped read on its own: force and torque as stored
/// (the whole-body command's f in world and tau in body, see docs/ros.md).
struct WrenchData {
  std::int64_t stamp_ns = 0;
  Vec3 force{};
  Vec3 torque{};
};

/// A tf2_msgs/TFMessage: its transforms.
struct TfData {
  std::vector<TransformData> transforms;
};

/// What one bag message converts to. ImageData comes from sensor_msgs/Image
/// and sensor_msgs/CompressedImage alike; JointStateData's reference is empty
/// (references are a topic of their own: BagReader::read_joint_states).
using BagPayload = std::variant<ImuData, CloudData, ImageData, JointStateData, PoseData,
                                BaseStateData, EePlanData, WrenchData, TfData>;

/// One message of a bag, converted.
struct BagMessage {
  std::string topic;
  std::string type;        ///< ROS type, e.g. "sensor_msgs/Imu"
  std::int64_t record_ns;  ///< the bag's record time, amflow ns (epoch subtracted)
  BagPayload payload;
};

/// A topic of a bag.
struct TopicInfo {
  std::string topic;
  std::string type;  ///< ROS type, e.g. "sensor_msgs/PointCloud2"
  std::size_t count = 0;
};

/// Bag compression (rosbag's chunk compression).
enum class BagCompression { kNone, kLz4, kBz2 };

/// Writes amflow messages into a new bag. Each message is recorded at its
/// header stamp (ROS time 0 is recorded at rosbag's TIME_MIN, 1 ns, since
/// rosbag refuses 0; the header keeps 0). A topic keeps the ROS type of its
/// first message: writing another type on it throws. Not thread-safe.
class BagWriter {
 public:
  /// Creates (truncates) `path`. @throws std::invalid_argument for bad options,
  /// std::runtime_error if the file cannot be created.
  explicit BagWriter(const std::string& path, const ConvertOptions& options = {},
                     BagCompression compression = BagCompression::kNone);
  ~BagWriter();  ///< closes the bag (errors are swallowed: call close() to see them)
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  void write(const std::string& topic, const ImuData& m);    ///< sensor_msgs/Imu
  void write(const std::string& topic, const CloudData& m);  ///< sensor_msgs/PointCloud2
  void write(const std::string& topic, const ImageData& m);  ///< sensor_msgs/Image
  /// sensor_msgs/CompressedImage in the options' format.
  void write_compressed(const std::string& topic, const ImageData& m);
  /// sensor_msgs/JointState; the references, if any, as a JointState on
  /// `reference_topic` (they are dropped when it is empty).
  void write(const std::string& topic, const JointStateData& m,
             const std::string& reference_topic = "");
  void write(const std::string& topic, const PoseData& m);       ///< geometry_msgs/PoseStamped
  void write(const std::string& topic, const BaseStateData& m);  ///< nav_msgs/Odometry
  void write(const std::string& topic, const EePlanData& m);     ///< nav_msgs/Path
  /// geometry_msgs/WrenchStamped on `wrench_topic` and the joint references
  /// (and gripper) as sensor_msgs/JointState on `joints_topic`.
  void write(const std::string& wrench_topic, const std::string& joints_topic,
             const WholeBodyCommandData& m);
  /// tf2_msgs/TFMessage recorded at `record_ns` (usually "/tf").
  void write(const std::string& topic, const TfData& m, std::int64_t record_ns);
  /// rosgraph_msgs/Clock (usually "/clock").
  void write_clock(const std::string& topic, std::int64_t now_ns);

  /// Writes the index and closes the file. @throws std::runtime_error.
  void close();
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How BagReader reads a bag whose index rosbag cannot read: one cut off
/// mid-recording (a robot that lost power, a copy that stopped) or whose
/// writer never closed it. Such a bag is read as `rosbag reindex` reads it:
/// its chunk records in file order from the start, keeping the whole ones
/// (and their messages in record-time order); what follows the last whole
/// chunk is lost and described here.
struct BagRecovery {
  bool recovered = false;  ///< false: the bag was read through its index; nothing below applies
  /// Why the index cannot be read, as a clause after the bag's name: "has no
  /// index (its writer never closed it)", "is cut off before its index (...)",
  /// "has a cut-off or damaged index (...)".
  std::string cause;
  std::uint64_t file_bytes = 0;
  std::uint64_t chunks = 0;     ///< whole chunks read
  std::uint64_t messages = 0;   ///< messages in them
  std::uint64_t lost_from = 0;  ///< the first byte after them in no whole record (file_bytes: none)
  std::uint64_t lost_bytes = 0;  ///< file_bytes - lost_from
  /// What the lost bytes are: "a chunk cut off after 40000 of its 786432
  /// bytes", "an unfinished chunk (...)", "the index"...; empty if none.
  std::string lost_what;
  /// Whole message records in the lost bytes (a cut-off uncompressed
  /// chunk's): at least that many messages are lost; what the file lacks
  /// past the cut cannot be counted.
  std::uint64_t lost_messages = 0;
  bool lost_messages_counted = true;  ///< false: the cut-off chunk is compressed, not counted
  /// The file ends in the records that follow the last whole chunk (its
  /// index records, or the index), not inside a chunk: `rosbag reindex` then
  /// drops that chunk too (it stops at the first record it cannot read).
  bool cut_after_chunk = false;

  /// The lost bytes in words: "nothing", or "the last 123 bytes, from byte
  /// 4567: a chunk cut off after 40000 of its 786432 bytes, 12 whole messages".
  std::string lost() const;
};

/// Reads a bag and converts its messages back.
class BagReader {
 public:
  /// Opens `path`. A bag whose index cannot be read (cut off, or never
  /// closed) is read as its whole chunks (recovery() says what was lost).
  /// @throws std::invalid_argument for bad options, std::runtime_error if the
  /// file is missing or not a bag, or is cut off before its first whole
  /// chunk (inside its file header, or its first chunk).
  explicit BagReader(const std::string& path, const ConvertOptions& options = {});
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  /// Every topic with its type and message count, sorted by name.
  std::vector<TopicInfo> topics() const;

  /// Calls `f` for every message of `topics` in record-time order (all
  /// topics when empty). @throws std::runtime_error for an absent topic, a
  /// type this library does not convert, or a message that does not convert.
  void for_each(const std::vector<std::string>& topics,
                const std::function<void(const BagMessage&)>& f) const;

  /// Where a message did not convert: its topic, record time (amflow ns) and
  /// why (the converter's message, naming the type and field).
  using ConversionError =
      std::function<void(const std::string& topic, std::int64_t record_ns, const std::string& why)>;

  /// for_each() that skips a message that does not convert and reports it to
  /// `on_error` instead of throwing; reading goes on. An absent topic, a type
  /// this library does not convert, or a damaged bag still throw.
  void for_each(const std::vector<std::string>& topics,
                const std::function<void(const BagMessage&)>& f,
                const ConversionError& on_error) const;

  /// Every message of `topic` as a `T` (ImuData, CloudData...), in order.
  /// @throws std::runtime_error if the topic is absent or of another type.
  template <class T>
  std::vector<T> read(const std::string& topic) const {
    std::vector<T> out;
    read_into(topic, BagPayload(T{}).index(),
              [&](const BagPayload& p) { out.push_back(std::get<T>(p)); });
    return out;
  }

  /// JointStates of `topic` with their references from `reference_topic`
  /// matched by stamp (none when it is empty; a state without a reference of
  /// its stamp keeps an empty one, as BagWriter writes none for it).
  /// @throws std::runtime_error if a topic is absent or of another type.
  std::vector<JointStateData> read_joint_states(const std::string& topic,
                                                const std::string& reference_topic) const;

  /// Whole-body commands from their two topics, matched by stamp.
  /// @throws std::runtime_error for a wrench without joint references.
  std::vector<WholeBodyCommandData> read_whole_body_commands(const std::string& wrench_topic,
                                                             const std::string& joints_topic) const;

  const std::string& path() const;

  /// Whether the bag was read without its index, and what it lost.
  const BagRecovery& recovery() const;

 private:
  /// Calls `f` for each message of `topic`, which must convert to the
  /// payload alternative `expected_index`.
  void read_into(const std::string& topic, std::size_t expected_index,
                 const std::function<void(const BagPayload&)>& f) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow::ros_bridge
