#pragma once
/// @file
/// The record stream from ros_bridge's bag sink (src/bag_recorder.cpp)
/// to its writer process, amflow-bag-writer (plugins/ros_bridge/src/
/// bag_writer_main.cpp), which writes the ROS 1 bag. One header for both
/// ends: C++17 and C++20 clean, no ROS and no SDK include.
///
/// Why a process: ROS's headers do not compile as C++20, and a writer of its
/// own survives amflow: if amflow crashes or is killed, the writer reads EOF
/// and still closes the bag (index written, a valid bag).
///
/// The stream, over a Unix stream socket (the writer's stdin), native byte
/// order (both ends come from one build):
///   kMagic (8 bytes), then records: u32 kind, u32 body length, the body.
///   kOpen    str path, u8 compression (0 none, 1 lz4, 2 bz2)
///   kTopic   u32 id, u8 payload, str topic, str second topic, str tf child
///   kMessage u32 id, the payload (encode() of the topic's struct)
///   kEnd     (empty): the run ended; close the bag.
///   kStatic  a TransformData (stamp, parent, child, translation, rotation):
///            a fixed transform, written on /tf_static (a sensor's mount).
/// Strings are u32 length + bytes; vectors u64 count + elements. The writer
/// answers on its stdout with JSON lines: {"ready": true} or {"error": ...}
/// once the bag is open, then {"messages": N, ...} or {"error": ...} at the
/// end.
///
/// Decoding checks every length against the bytes there are: a malformed
/// record throws wire::Error naming what was being read.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "amflow/ros_bridge/types.hpp"

namespace amflow::ros_bridge::wire {

/// The stream's first 8 bytes.
inline constexpr char kMagic[8] = {'A', 'M', 'F', 'B', 'A', 'G', '1', '\n'};
/// Largest record body accepted (a 4K RGB image is 25 MB; a cloud of a
/// million points 21 MB).
inline constexpr std::uint32_t kMaxRecord = 256u << 20;
/// Bytes of a record header (kind, length).
inline constexpr std::size_t kHeaderSize = 8;

/// What a record is.
enum class Kind : std::uint32_t { kOpen = 1, kTopic = 2, kMessage = 3, kEnd = 4, kStatic = 5 };

/// The plain struct a topic carries.
enum class Payload : std::uint8_t {
  kImu = 1,
  kCloud = 2,
  kImage = 3,
  kJointState = 4,
  kPose = 5,
  kBaseState = 6,
  kEePlan = 7,
  kCommand = 8,
};

/// A malformed record or stream.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The body of a kOpen record.
struct OpenRecord {
  std::string path;              ///< the bag to create
  std::uint8_t compression = 0;  ///< 0 none, 1 lz4, 2 bz2
};

/// The body of a kTopic record: declares topic `id`.
struct TopicRecord {
  std::uint32_t id = 0;
  Payload payload = Payload::kImu;
  std::string topic;  ///< e.g. "/sim/imu"
  /// JointState: the references' topic ("" drops them); command: the joint
  /// references' topic; otherwise unused.
  std::string topic2;
  /// BaseState: the tf child frame written on /tf ("" writes no tf).
  std::string tf_child;
};

/// Appends to a byte buffer.
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  /// A trivially copyable value, its bytes as they are.
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>, "put() copies bytes");
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out_.insert(out_.end(), p, p + sizeof v);
  }
  void str(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
  }
  void f64s(const std::vector<double>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
    out_.insert(out_.end(), p, p + v.size() * sizeof(double));
  }
  std::vector<std::uint8_t>& buffer() { return out_; }

 private:
  std::vector<std::uint8_t>& out_;
};

/// Reads a record body; every read is bounds-checked.
class Reader {
 public:
  /// `what` names the record in errors ("record 12 (message on /sim/imu)").
  Reader(const std::uint8_t* data, std::size_t size, std::string what)
      : p_(data), n_(size), what_(std::move(what)) {}
  template <class T>
  T get(const char* field) {
    static_assert(std::is_trivially_copyable_v<T>, "get() copies bytes");
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, p_ + off_, sizeof v);
    off_ += sizeof v;
    return v;
  }
  std::string str(const char* field) {
    const auto len = get<std::uint32_t>(field);
    need(len, field);
    std::string s(reinterpret_cast<const char*>(p_ + off_), len);
    off_ += len;
    return s;
  }
  /// A count of elements of `element_size` bytes each, checked against the rest.
  std::size_t count(std::size_t element_size, const char* field) {
    const auto c = get<std::uint64_t>(field);
    if (element_size > 0 && c > (n_ - off_) / element_size)
      throw Error(what_ + ": " + field + ": " + std::to_string(c) + " elements of " +
                  std::to_string(element_size) + " bytes, but only " + std::to_string(n_ - off_) +
                  " bytes are left");
    return static_cast<std::size_t>(c);
  }
  std::vector<double> f64s(const char* field) {
    std::vector<double> v(count(sizeof(double), field));
    if (!v.empty()) std::memcpy(v.data(), p_ + off_, v.size() * sizeof(double));
    off_ += v.size() * sizeof(double);
    return v;
  }
  const std::uint8_t* bytes(std::size_t n, const char* field) {
    need(n, field);
    const std::uint8_t* b = p_ + off_;
    off_ += n;
    return b;
  }
  /// Throws unless every byte was read.
  void finish() const {
    if (off_ != n_)
      throw Error(what_ + ": " + std::to_string(n_ - off_) + " bytes left over after the fields");
  }
  const std::string& what() const { return what_; }

 private:
  void need(std::size_t k, const char* field) const {
    if (k > n_ - off_)
      throw Error(what_ + ": truncated at " + field + " (needs " + std::to_string(k) + " bytes, " +
                  std::to_string(n_ - off_) + " left)");
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t off_ = 0;
  std::string what_;
};

/// Starts a record: appends its header with a length to be patched by
/// end_record(). Returns the header's offset.
inline std::size_t begin_record(std::vector<std::uint8_t>& out, Kind kind) {
  const std::size_t at = out.size();
  Writer w(out);
  w.put(static_cast<std::uint32_t>(kind));
  w.put(std::uint32_t{0});
  return at;
}
/// Patches the length of the record begun at `at`. @throws Error if too long.
inline void end_record(std::vector<std::uint8_t>& out, std::size_t at) {
  const std::size_t len = out.size() - at - kHeaderSize;
  if (len > kMaxRecord)
    throw Error("a record of " + std::to_string(len) + " bytes is over the limit of " +
                std::to_string(kMaxRecord));
  const auto l = static_cast<std::uint32_t>(len);
  std::memcpy(out.data() + at + 4, &l, sizeof l);
}

/// A record's header, checked: a known kind, a length within kMaxRecord.
struct RecordHeader {
  Kind kind = Kind::kEnd;
  std::uint32_t length = 0;
};
/// @throws Error for an unknown kind or a length over kMaxRecord.
inline RecordHeader decode_header(const std::uint8_t* p, std::uint64_t index) {
  std::uint32_t k, l;
  std::memcpy(&k, p, 4);
  std::memcpy(&l, p + 4, 4);
  const std::string where = "record " + std::to_string(index);
  if (k < 1 || k > 5) throw Error(where + ": unknown record kind " + std::to_string(k));
  if (l > kMaxRecord)
    throw Error(where + ": length " + std::to_string(l) + " is over the limit of " +
                std::to_string(kMaxRecord));
  return {static_cast<Kind>(k), l};
}

// --- bodies -----------------------------------------------------------------

inline void encode(Writer& w, const OpenRecord& r) {
  w.str(r.path);
  w.put(r.compression);
}
inline void decode(Reader& r, OpenRecord& o) {
  o.path = r.str("path");
  o.compression = r.get<std::uint8_t>("compression");
  if (o.compression > 2)
    throw Error(r.what() + ": compression " + std::to_string(o.compression) +
                " is not 0 (none), 1 (lz4) or 2 (bz2)");
}

inline void encode(Writer& w, const TopicRecord& t) {
  w.put(t.id);
  w.put(static_cast<std::uint8_t>(t.payload));
  w.str(t.topic);
  w.str(t.topic2);
  w.str(t.tf_child);
}
inline void decode(Reader& r, TopicRecord& t) {
  t.id = r.get<std::uint32_t>("id");
  const auto p = r.get<std::uint8_t>("payload");
  if (p < 1 || p > 8) throw Error(r.what() + ": unknown payload " + std::to_string(p));
  t.payload = static_cast<Payload>(p);
  t.topic = r.str("topic");
  t.topic2 = r.str("topic2");
  t.tf_child = r.str("tf_child");
}

inline void encode(Writer& w, const ImuData& m) {
  w.put(m.stamp_ns);
  w.put(m.angular_velocity);
  w.put(m.linear_acceleration);
}
inline void decode(Reader& r, ImuData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.angular_velocity = r.get<Vec3>("angular_velocity");
  m.linear_acceleration = r.get<Vec3>("linear_acceleration");
}

/// Bytes of one point on the wire (x y z intensity time_offset as float32, line).
inline constexpr std::size_t kPointSize = 5 * sizeof(float) + 1;

inline void encode(Writer& w, const CloudData& m) {
  w.put(m.stamp_ns);
  w.put(m.duration);
  w.put(static_cast<std::uint64_t>(m.points.size()));
  auto& out = w.buffer();
  std::size_t at = out.size();
  out.resize(at + m.points.size() * kPointSize);
  for (const CloudPoint& p : m.points) {
    const float f[5] = {p.x, p.y, p.z, p.intensity, p.time_offset};
    std::memcpy(out.data() + at, f, sizeof f);
    out[at + sizeof f] = p.line;
    at += kPointSize;
  }
}
inline void decode(Reader& r, CloudData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.duration = r.get<double>("duration");
  m.points.resize(r.count(kPointSize, "points"));
  const std::uint8_t* b = r.bytes(m.points.size() * kPointSize, "points");
  for (CloudPoint& p : m.points) {
    float f[5];
    std::memcpy(f, b, sizeof f);
    p = {f[0], f[1], f[2], f[3], f[4], b[sizeof f]};
    b += kPointSize;
  }
}

inline void encode(Writer& w, const ImageData& m) {
  w.put(m.stamp_ns);
  w.put(static_cast<std::int32_t>(m.width));
  w.put(static_cast<std::int32_t>(m.height));
  w.put(static_cast<std::int32_t>(m.channels));
  w.put(static_cast<std::uint64_t>(m.data.size()));
  w.buffer().insert(w.buffer().end(), m.data.begin(), m.data.end());
}
inline void decode(Reader& r, ImageData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.width = r.get<std::int32_t>("width");
  m.height = r.get<std::int32_t>("height");
  m.channels = r.get<std::int32_t>("channels");
  const std::size_t n = r.count(1, "data");
  const std::uint8_t* b = r.bytes(n, "data");
  m.data.assign(b, b + n);
}

inline void encode(Writer& w, const JointStateData& m) {
  w.put(m.stamp_ns);
  w.f64s(m.position);
  w.f64s(m.velocity);
  w.f64s(m.reference);
}
inline void decode(Reader& r, JointStateData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.position = r.f64s("position");
  m.velocity = r.f64s("velocity");
  m.reference = r.f64s("reference");
}

inline void encode(Writer& w, const PoseData& m) {
  w.put(m.stamp_ns);
  w.put(m.position);
  w.put(m.orientation);
}
inline void decode(Reader& r, PoseData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.position = r.get<Vec3>("position");
  m.orientation = r.get<Quat>("orientation");
}

inline void encode(Writer& w, const BaseStateData& m) {
  w.put(m.stamp_ns);
  w.put(m.p);
  w.put(m.v);
  w.put(m.eta);
  w.put(m.omega);
  w.put(m.flags);
}
inline void decode(Reader& r, BaseStateData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.p = r.get<Vec3>("p");
  m.v = r.get<Vec3>("v");
  m.eta = r.get<Vec3>("eta");
  m.omega = r.get<Vec3>("omega");
  m.flags = r.get<std::uint32_t>("flags");
}

/// Bytes of one EE waypoint on the wire.
inline constexpr std::size_t kWaypointSize = 8 + 3 * 8 + 4 * 8 + 8;

inline void encode(Writer& w, const EePlanData& m) {
  w.put(m.stamp_ns);
  w.put(static_cast<std::uint64_t>(m.waypoints.size()));
  for (const EeWaypointData& p : m.waypoints) {
    w.put(p.t_ns);
    w.put(p.position);
    w.put(p.orientation);
    w.put(p.gripper_width);
  }
}
inline void decode(Reader& r, EePlanData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.waypoints.resize(r.count(kWaypointSize, "waypoints"));
  for (EeWaypointData& p : m.waypoints) {
    p.t_ns = r.get<std::int64_t>("waypoint.t");
    p.position = r.get<Vec3>("waypoint.position");
    p.orientation = r.get<Quat>("waypoint.orientation");
    p.gripper_width = r.get<double>("waypoint.gripper_width");
  }
}

inline void encode(Writer& w, const WholeBodyCommandData& m) {
  w.put(m.stamp_ns);
  w.put(m.f);
  w.put(m.tau);
  w.f64s(m.q_ref);
  w.put(m.gripper_width);
}
inline void decode(Reader& r, WholeBodyCommandData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.f = r.get<Vec3>("f");
  m.tau = r.get<Vec3>("tau");
  m.q_ref = r.f64s("q_ref");
  m.gripper_width = r.get<double>("gripper_width");
}

inline void encode(Writer& w, const TransformData& m) {
  w.put(m.stamp_ns);
  w.str(m.parent_frame);
  w.str(m.child_frame);
  w.put(m.translation);
  w.put(m.rotation);
}
inline void decode(Reader& r, TransformData& m) {
  m.stamp_ns = r.get<std::int64_t>("stamp");
  m.parent_frame = r.str("parent_frame");
  m.child_frame = r.str("child_frame");
  m.translation = r.get<Vec3>("translation");
  m.rotation = r.get<Quat>("rotation");
}

/// Appends one whole record of `kind` whose body is encode(body).
template <class T>
void append_record(std::vector<std::uint8_t>& out, Kind kind, const T& body) {
  const std::size_t at = begin_record(out, kind);
  Writer w(out);
  encode(w, body);
  end_record(out, at);
}

/// Appends a kMessage record: topic `id`, then encode(message).
template <class T>
void append_message(std::vector<std::uint8_t>& out, std::uint32_t id, const T& message) {
  const std::size_t at = begin_record(out, Kind::kMessage);
  Writer w(out);
  w.put(id);
  encode(w, message);
  end_record(out, at);
}

/// Appends the kEnd record.
inline void append_end(std::vector<std::uint8_t>& out) {
  end_record(out, begin_record(out, Kind::kEnd));
}

}  // namespace amflow::ros_bridge::wire
