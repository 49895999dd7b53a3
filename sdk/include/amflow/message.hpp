#pragma once
/// @file
/// What makes a struct a message: a stable type name and a field visitor.
///
/// A message type `T` is a plain struct with
///  - `static constexpr std::string_view kTypeName` (e.g. "amflow.msgs.Imu"),
///    used to check connections across plugin boundaries;
///  - a member `Time stamp`;
///  - `template <class V> void visit(V& v) const` that calls `v(name, field)`
///    for each numeric field worth recording (see FieldSink);
///  - optionally `static constexpr bool kGuardFinite = true` for commands: the
///    engine refuses to deliver such a message if any visited field is not
///    finite, and treats it as a fault of the node that published it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <string_view>
#include <type_traits>
#include <vector>

#include "amflow/time.hpp"

namespace amflow {

/// Shape of a visited field, so that a recorder can name its columns.
enum class FieldShape { kScalar, kVector3, kQuaternion, kArray };

/// Receives the flattened numeric fields of a message.
class FieldSink {
 public:
  virtual ~FieldSink() = default;
  /// One number: component `index` of `count` of field `name`.
  virtual void value(std::string_view name, FieldShape shape, std::size_t index, std::size_t count,
                     double v) = 0;
};

namespace detail {

/// Adapts a FieldSink to the `v(name, field)` calls of a message's visit().
struct FieldVisitor {
  FieldSink& sink;
  void operator()(std::string_view n, double x) { sink.value(n, FieldShape::kScalar, 0, 1, x); }
  void operator()(std::string_view n, float x) { (*this)(n, static_cast<double>(x)); }
  void operator()(std::string_view n, bool x) { (*this)(n, x ? 1.0 : 0.0); }
  template <class I>
  requires std::is_integral_v<I>
  void operator()(std::string_view n, I x) { (*this)(n, static_cast<double>(x)); }
  void operator()(std::string_view n, const Time& t) { (*this)(n, t.seconds()); }
  void operator()(std::string_view n, const Eigen::Vector3d& x) {
    for (int i = 0; i < 3; ++i) sink.value(n, FieldShape::kVector3, i, 3, x[i]);
  }
  void operator()(std::string_view n, const Eigen::Quaterniond& q) {
    const double c[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int i = 0; i < 4; ++i) sink.value(n, FieldShape::kQuaternion, i, 4, c[i]);
  }
  void operator()(std::string_view n, const Eigen::VectorXd& x) {
    for (Eigen::Index i = 0; i < x.size(); ++i)
      sink.value(n, FieldShape::kArray, static_cast<std::size_t>(i),
                 static_cast<std::size_t>(x.size()), x[i]);
  }
  void operator()(std::string_view n, const std::vector<double>& x) {
    for (std::size_t i = 0; i < x.size(); ++i) sink.value(n, FieldShape::kArray, i, x.size(), x[i]);
  }
};

template <class T>
concept HasGuardFinite = requires {
  T::kGuardFinite;
};

template <class T>
constexpr bool guard_finite() {
  if constexpr (HasGuardFinite<T>)
    return T::kGuardFinite;
  else
    return false;
}

/// Finds the first non-finite field of a message, without allocating.
struct FiniteCheck final : FieldSink {
  std::string_view bad_field;
  std::size_t bad_index = 0;
  bool ok = true;
  void value(std::string_view name, FieldShape, std::size_t index, std::size_t, double v) override {
    if (ok && !std::isfinite(v)) {
      ok = false;
      bad_field = name;
      bad_index = index;
    }
  }
};

}  // namespace detail

/// Type-erased description of a message type, shared by ports and the engine.
struct MessageType {
  std::string_view name;  ///< stable type name, e.g. "amflow.msgs.Imu"
  std::size_t size;       ///< sizeof(T): a cheap layout check across plugins
  bool guard_finite;      ///< refuse non-finite values (commands)
  /// Flattens a message (which must be of this type) into `sink`.
  void (*visit)(const void* msg, FieldSink& sink);
  /// The message's stamp.
  Time (*stamp)(const void* msg);
};

/// The MessageType of `T`; one instance per type and per binary.
template <class T>
const MessageType& message_type() {
  static const MessageType info{T::kTypeName, sizeof(T), detail::guard_finite<T>(),
                                [](const void* m, FieldSink& s) {
                                  detail::FieldVisitor v{s};
                                  static_cast<const T*>(m)->visit(v);
                                },
                                [](const void* m) { return static_cast<const T*>(m)->stamp; }};
  return info;
}

}  // namespace amflow
