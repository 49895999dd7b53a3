#pragma once
/// @file
/// What makes a struct a message: a stable type name and its fields.
///
/// A message type `T` is a plain struct with
///  - `static constexpr std::string_view kTypeName` (e.g. "amflow.msgs.Imu"),
///    used to check connections across plugin boundaries;
///  - a member `Time stamp`;
///  - `template <class F> static constexpr void fields(F& f)` that calls
///    `f("name", &T::member, FieldMeta{unit, frame, record})` once for
///    *every* data member, in declaration order (fields.hpp). From it
///    message_type<T>() computes a 64-bit layout fingerprint (field names,
///    field types, offsets, sizeof and alignment, recursing into the element
///    type of a `std::vector<E>`, which needs a `fields` of its own). The
///    loader compares fingerprints across plugins and with the framework, so
///    a plugin built against another definition of a message is refused at
///    load instead of reading garbage. Recording, the finite guard and the
///    value faults see the fields it marks as recorded (visit_fields()), with
///    their units and frames;
///  - optionally `static constexpr bool kGuardFinite = true` for commands: the
///    engine refuses to deliver such a message if any recorded field is not
///    finite, and treats it as a fault of the node that published it.
///
/// Instead of fields(), a type may still declare the two lists of SDK ABI 3:
/// `template <class L> static void layout(L& l)` calling `l("name",
/// &T::member)` for every member (the fingerprint), and `template <class V>
/// void visit(V& v) const` calling `v(name, value)` for the recorded fields
/// (columns without units).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "amflow/fields.hpp"
#include "amflow/time.hpp"

namespace amflow {

/// Shape of a visited field, so that a recorder can name its columns.
enum class FieldShape {
  kScalar,      ///< one number: column `name`
  kVector3,     ///< x, y, z: `name.x` ...
  kQuaternion,  ///< w, x, y, z: `name.w` ...
  kArray,       ///< a vector of numbers: `name[0]` ...
  kCount,       ///< the number of elements of the vector `name`: column `num_<name>`
};

/// A recorded field as a FieldSink receives it.
struct SinkField {
  std::string_view name;  ///< as in the message's fields() (a count: the vector's name)
  FieldShape shape = FieldShape::kScalar;
  std::string_view unit;   ///< FieldMeta::unit ("" if none or not declared)
  std::string_view frame;  ///< FieldMeta::frame ("" if none or not declared)
};

/// Receives the flattened numeric fields of a message.
class FieldSink {
 public:
  virtual ~FieldSink() = default;
  /// One number: component `index` of `count` of `field`.
  virtual void value(const SinkField& field, std::size_t index, std::size_t count, double v) = 0;
};

namespace detail {

/// Adapts a FieldSink to the `v(name, value, meta)` calls of visit_fields().
struct FieldVisitor {
  FieldSink& sink;
  static SinkField field(std::string_view n, FieldShape shape, const FieldMeta& m) {
    return {n, shape, m.unit, m.frame};
  }
  void operator()(std::string_view n, double x, const FieldMeta& m) {
    sink.value(field(n, FieldShape::kScalar, m), 0, 1, x);
  }
  void operator()(std::string_view n, float x, const FieldMeta& m) {
    (*this)(n, static_cast<double>(x), m);
  }
  void operator()(std::string_view n, bool x, const FieldMeta& m) { (*this)(n, x ? 1.0 : 0.0, m); }
  template <class I>
  requires std::is_integral_v<I>
  void operator()(std::string_view n, I x, const FieldMeta& m) {
    if (m.record == Record::kCount || m.record == Record::kElements)
      sink.value(SinkField{n, FieldShape::kCount, "1", ""}, 0, 1, static_cast<double>(x));
    else
      sink.value(field(n, FieldShape::kScalar, m), 0, 1, static_cast<double>(x));
  }
  void operator()(std::string_view n, const Time& t, const FieldMeta& m) {
    (*this)(n, t.seconds(), m);
  }
  void operator()(std::string_view n, const Eigen::Vector3d& x, const FieldMeta& m) {
    const SinkField f = field(n, FieldShape::kVector3, m);
    for (int i = 0; i < 3; ++i) sink.value(f, i, 3, x[i]);
  }
  void operator()(std::string_view n, const Eigen::Quaterniond& q, const FieldMeta& m) {
    const SinkField f = field(n, FieldShape::kQuaternion, m);
    const double c[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int i = 0; i < 4; ++i) sink.value(f, i, 4, c[i]);
  }
  void operator()(std::string_view n, const Eigen::VectorXd& x, const FieldMeta& m) {
    const SinkField f = field(n, FieldShape::kArray, m);
    for (Eigen::Index i = 0; i < x.size(); ++i)
      sink.value(f, static_cast<std::size_t>(i), static_cast<std::size_t>(x.size()), x[i]);
  }
  void operator()(std::string_view n, const std::vector<double>& x, const FieldMeta& m) {
    const SinkField f = field(n, FieldShape::kArray, m);
    for (std::size_t i = 0; i < x.size(); ++i) sink.value(f, i, x.size(), x[i]);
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
  void value(const SinkField& f, std::size_t index, std::size_t, double v) override {
    if (ok && !std::isfinite(v)) {
      ok = false;
      bad_field = f.name;
      bad_index = index;
    }
  }
};

}  // namespace detail

namespace detail {

// ------------------------------------------------------------ fingerprints

/// FNV-1a 64 over bytes; the building block of layout fingerprints.
inline constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;
inline constexpr std::uint64_t fnv1a(std::uint64_t h, std::string_view s) {
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}
inline constexpr std::uint64_t fnv1a(std::uint64_t h, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) {
    h ^= (v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

template <class T>
concept HasLayout = requires(int& l) {
  T::layout(l);
};

template <class>
inline constexpr bool kAlwaysFalse = false;

template <class T>
std::uint64_t struct_fingerprint();

/// The fingerprint of a field type: its kind, size and alignment, and the
/// fingerprint of what it contains (element types, nested message structs).
template <class F>
std::uint64_t field_type_fingerprint() {
  std::uint64_t h = fnv1a(kFnvOffset, std::uint64_t{sizeof(F)});
  h = fnv1a(h, std::uint64_t{alignof(F)});
  if constexpr (std::is_same_v<F, bool>) {
    return fnv1a(h, "bool");
  } else if constexpr (std::is_floating_point_v<F>) {
    return fnv1a(h, "float");
  } else if constexpr (std::is_integral_v<F>) {
    return fnv1a(h, std::is_signed_v<F> ? "int" : "uint");
  } else if constexpr (std::is_enum_v<F>) {
    return fnv1a(fnv1a(h, "enum"), field_type_fingerprint<std::underlying_type_t<F>>());
  } else if constexpr (std::is_same_v<F, Time>) {
    return fnv1a(fnv1a(h, "Time"), field_type_fingerprint<decltype(Time::ns)>());
  } else if constexpr (IsEigenMatrix<F>::value) {
    h = fnv1a(fnv1a(h, "Eigen::Matrix"), field_type_fingerprint<typename F::Scalar>());
    h = fnv1a(h, static_cast<std::uint64_t>(F::RowsAtCompileTime));
    h = fnv1a(h, static_cast<std::uint64_t>(F::ColsAtCompileTime));
    return fnv1a(h, static_cast<std::uint64_t>(F::Options));
  } else if constexpr (IsEigenQuaternion<F>::value) {
    return fnv1a(fnv1a(h, "Eigen::Quaternion"), field_type_fingerprint<typename F::Scalar>());
  } else if constexpr (IsStdVector<F>::value) {
    return fnv1a(fnv1a(h, "std::vector"), field_type_fingerprint<typename F::value_type>());
  } else if constexpr (IsStdArray<F>::value) {
    h = fnv1a(fnv1a(h, "std::array"), field_type_fingerprint<typename F::value_type>());
    return fnv1a(h, std::uint64_t{std::tuple_size_v<F>});
  } else if constexpr (std::is_same_v<F, std::string>) {
    return fnv1a(h, "std::string");
  } else if constexpr (HasFields<F> || HasLayout<F>) {
    return fnv1a(fnv1a(h, "struct"), struct_fingerprint<F>());
  } else {
    static_assert(kAlwaysFalse<F>,
                  "amflow: a message field has a type the layout fingerprint does not know: use "
                  "scalars, enums, Time, fixed Eigen matrices/quaternions, std::vector, "
                  "std::array, std::string, or a struct with its own `template <class F> static "
                  "constexpr void fields(F& f)`");
    return h;
  }
}

/// Feeds the `l("name", &T::member)` calls of T::layout (or the
/// `f("name", &T::member, meta)` calls of T::fields: the same hash, the
/// meta aside) into a hash.
template <class T>
struct LayoutHasher {
  const T* probe;
  std::uint64_t h = kFnvOffset;
  std::uint64_t fields = 0;
  template <class F>
  void operator()(std::string_view name, F T::*member, const FieldMeta& = {}) {
    const auto offset = static_cast<std::uint64_t>(
        reinterpret_cast<const unsigned char*>(&(probe->*member)) -
        reinterpret_cast<const unsigned char*>(probe));
    h = fnv1a(h, name);
    h = fnv1a(h, offset);
    h = fnv1a(h, field_type_fingerprint<F>());
    ++fields;
  }
};

/// The fingerprint of a struct with `fields` (or `layout`): every field's
/// name, offset and type, then the struct's sizeof and alignment.
template <class T>
std::uint64_t struct_fingerprint() {
  static_assert(HasFields<T> || HasLayout<T>,
                "amflow: this message type (or an element type of one of its vectors) has no "
                "field description: add `template <class F> static constexpr void fields(F& f) "
                "{ f(\"stamp\", &T::stamp, {.unit = \"s\", .record = Record::kNo}); ... }` "
                "naming every data member in order");
  static_assert(std::is_default_constructible_v<T>,
                "amflow: a message type must be default-constructible");
  const T probe{};
  LayoutHasher<T> l{&probe};
  if constexpr (HasFields<T>)
    T::fields(l);
  else
    T::layout(l);
  std::uint64_t h = fnv1a(l.h, l.fields);
  h = fnv1a(h, std::uint64_t{sizeof(T)});
  return fnv1a(h, std::uint64_t{alignof(T)});
}

}  // namespace detail

/// Type-erased description of a message type, shared by ports and the engine.
struct MessageType {
  std::string_view name;     ///< stable type name, e.g. "amflow.msgs.Imu"
  std::size_t size;          ///< sizeof(T)
  std::uint64_t fingerprint;  ///< layout fingerprint (see detail::struct_fingerprint)
  bool guard_finite;         ///< refuse non-finite values (commands)
  /// Flattens a message (which must be of this type) into `sink`.
  void (*visit)(const void* msg, FieldSink& sink);
  /// The message's stamp.
  Time (*stamp)(const void* msg);
  /// Its fields() as a table (field_table<T>()); empty for a type that
  /// declares layout() and visit() instead.
  std::span<const FieldDesc> fields;
};

/// The layout fingerprint of message type `T` (computed once per binary).
template <class T>
std::uint64_t layout_fingerprint() {
  static const std::uint64_t fp = detail::fnv1a(detail::struct_fingerprint<T>(), T::kTypeName);
  return fp;
}

namespace detail {
template <class T>
constexpr std::span<const FieldDesc> fields_if_any() {
  if constexpr (HasFields<T>)
    return field_table<T>();
  else
    return {};
}
}  // namespace detail

/// The MessageType of `T`; one instance per type and per binary.
template <class T>
const MessageType& message_type() {
  static const MessageType info{T::kTypeName,
                                sizeof(T),
                                layout_fingerprint<T>(),
                                detail::guard_finite<T>(),
                                [](const void* m, FieldSink& s) {
                                  detail::FieldVisitor v{s};
                                  visit_fields(*static_cast<const T*>(m), v);
                                },
                                [](const void* m) { return static_cast<const T*>(m)->stamp; },
                                detail::fields_if_any<T>()};
  return info;
}

}  // namespace amflow
