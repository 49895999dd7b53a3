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
//
// A body is its struct's fields in the order of its field list: the
// mirrors' `fields(m, f)` in types.hpp, the records' below. Each field is
// written by its type: a trivially copyable value (numbers, enums, Vec3,
// Quat) as its bytes; a std::string as u32 length + bytes; a std::vector as
// u64 count + its elements, which are their bytes, or for a struct with a
// field list its fields one after the other (no padding: a CloudPoint is 21
// bytes). A field list may give a field a check, `f(name, member, check)`
// with `std::string check(const T&)` returning why the decoded value is
// refused ("" if it is not): decoding throws at once, naming the record.

/// Refuses a compression other than 0 (none), 1 (lz4) or 2 (bz2).
inline std::string check_compression(const std::uint8_t& c) {
  if (c <= 2) return "";
  return "compression " + std::to_string(c) + " is not 0 (none), 1 (lz4) or 2 (bz2)";
}
/// Refuses a payload that is not one of Payload's.
inline std::string check_payload(const Payload& p) {
  const auto v = static_cast<unsigned>(p);
  if (v >= 1 && v <= 8) return "";
  return "unknown payload " + std::to_string(v);
}

template <class M, class F>
if_mirror<M, OpenRecord> fields(M& m, F&& f) {
  f("path", m.path);
  f("compression", m.compression, check_compression);
}
template <class M, class F>
if_mirror<M, TopicRecord> fields(M& m, F&& f) {
  f("id", m.id);
  f("payload", m.payload, check_payload);
  f("topic", m.topic);
  f("topic2", m.topic2);
  f("tf_child", m.tf_child);
}

namespace detail {

struct NoOp {
  template <class... A>
  constexpr void operator()(A&&...) const {}
};

/// Whether T has a field list (found by argument-dependent lookup).
template <class T, class = void>
struct HasFields : std::false_type {};
template <class T>
struct HasFields<T, std::void_t<decltype(fields(std::declval<T&>(), std::declval<NoOp&>()))>>
    : std::true_type {};

template <class T>
struct IsVector : std::false_type {};
template <class E, class A>
struct IsVector<std::vector<E, A>> : std::true_type {};

/// The bytes of a struct with a field list on the wire: `bytes` in all if
/// `fixed` (no strings or vectors inside), else the least it can take.
struct WireSize {
  std::size_t bytes = 0;
  bool fixed = true;
  template <class V, class... Check>
  constexpr void operator()(const char*, const V& v, Check&&...) {
    if constexpr (HasFields<V>::value) {
      fields(v, *this);
    } else if constexpr (std::is_same_v<V, std::string>) {
      bytes += sizeof(std::uint32_t);
      fixed = false;
    } else if constexpr (IsVector<V>::value) {
      bytes += sizeof(std::uint64_t);
      fixed = false;
    } else {
      static_assert(std::is_trivially_copyable_v<V>, "a wire field is copied as its bytes");
      bytes += sizeof(V);
    }
  }
};
template <class T>
constexpr WireSize wire_size_of() {
  const T probe{};
  WireSize s;
  fields(probe, s);
  return s;
}

/// Copies the fields of a fixed-size struct to / from consecutive bytes.
struct PutAt {
  std::uint8_t* p;
  template <class V, class... Check>
  void operator()(const char*, const V& v, Check&&...) {
    if constexpr (HasFields<V>::value) {
      fields(v, *this);
    } else {
      std::memcpy(p, &v, sizeof v);
      p += sizeof v;
    }
  }
};
struct GetAt {
  const std::uint8_t* p;
  template <class V, class... Check>
  void operator()(const char*, V& v, Check&&...) {
    if constexpr (HasFields<V>::value) {
      fields(v, *this);
    } else {
      std::memcpy(&v, p, sizeof v);
      p += sizeof v;
    }
  }
};

struct Encoder {
  Writer& w;
  template <class V, class... Check>
  void operator()(const char*, const V& v, Check&&...) {
    put(v);
  }
  template <class V>
  void put(const V& v) {
    if constexpr (HasFields<V>::value) {
      fields(v, *this);
    } else if constexpr (std::is_same_v<V, std::string>) {
      w.str(v);
    } else if constexpr (IsVector<V>::value) {
      using E = typename V::value_type;
      w.put(static_cast<std::uint64_t>(v.size()));
      auto& out = w.buffer();
      if constexpr (HasFields<E>::value) {
        constexpr WireSize kSize = wire_size_of<E>();
        if constexpr (kSize.fixed) {
          // One resize for the whole vector (a million points).
          const std::size_t at = out.size();
          out.resize(at + v.size() * kSize.bytes);
          PutAt to{out.data() + at};
          for (const E& e : v) fields(e, to);
        } else {
          for (const E& e : v) put(e);
        }
      } else {
        static_assert(std::is_trivially_copyable_v<E>, "a wire field is copied as its bytes");
        const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
        out.insert(out.end(), p, p + v.size() * sizeof(E));
      }
    } else {
      w.put(v);
    }
  }
};

struct Decoder {
  Reader& r;
  template <class V>
  void operator()(const char* name, V& v) {
    get(name, v);
  }
  template <class V, class Check>
  void operator()(const char* name, V& v, Check&& check) {
    get(name, v);
    const std::string why = check(v);
    if (!why.empty()) throw Error(r.what() + ": " + why);
  }
  template <class V>
  void get(const char* name, V& v) {
    if constexpr (HasFields<V>::value) {
      fields(v, *this);
    } else if constexpr (std::is_same_v<V, std::string>) {
      v = r.str(name);
    } else if constexpr (IsVector<V>::value) {
      using E = typename V::value_type;
      if constexpr (HasFields<E>::value) {
        constexpr WireSize kSize = wire_size_of<E>();
        v.resize(r.count(kSize.bytes, name));
        if constexpr (kSize.fixed) {
          GetAt from{r.bytes(v.size() * kSize.bytes, name)};
          for (E& e : v) fields(e, from);
        } else {
          for (E& e : v) get(name, e);
        }
      } else {
        static_assert(std::is_trivially_copyable_v<E>, "a wire field is copied as its bytes");
        v.resize(r.count(sizeof(E), name));
        const std::uint8_t* b = r.bytes(v.size() * sizeof(E), name);
        if (!v.empty()) std::memcpy(v.data(), b, v.size() * sizeof(E));
      }
    } else {
      v = r.get<V>(name);
    }
  }
};

}  // namespace detail

/// Appends `body` (a struct with a field list) to `w`.
template <class T>
void encode(Writer& w, const T& body) {
  static_assert(detail::HasFields<T>::value, "encode() needs the struct's fields(m, f)");
  fields(body, detail::Encoder{w});
}
/// Reads `body` (a struct with a field list) from `r`. @throws Error if the
/// bytes run out or a field's check refuses its value.
template <class T>
void decode(Reader& r, T& body) {
  static_assert(detail::HasFields<T>::value, "decode() needs the struct's fields(m, f)");
  fields(body, detail::Decoder{r});
}

/// Bytes of one point on the wire (x y z intensity time_offset as float32, line).
inline constexpr std::size_t kPointSize = detail::wire_size_of<CloudPoint>().bytes;
static_assert(kPointSize == 5 * sizeof(float) + 1);
/// Bytes of one EE waypoint on the wire.
inline constexpr std::size_t kWaypointSize = detail::wire_size_of<EeWaypointData>().bytes;
static_assert(kWaypointSize == 8 + 3 * 8 + 4 * 8 + 8);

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
