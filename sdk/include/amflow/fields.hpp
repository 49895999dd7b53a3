#pragma once
/// @file
/// A message's fields, declared once: name, type, unit, frame and what
/// recording does with each.
///
/// A message type declares
///
///     template <class F>
///     static constexpr void fields(F& f) {
///       f("stamp", &Imu::stamp, {.unit = "s", .record = Record::kNo});
///       f("angular_velocity", &Imu::angular_velocity, {.unit = "rad/s", .frame = "imu"});
///       ...
///     }
///
/// calling `f(name, &T::member, FieldMeta{...})` once for *every* data
/// member, in declaration order (the FieldMeta may be left out). Everything
/// else is derived from that one list:
///  - the layout fingerprint the loader compares across plugins (names,
///    offsets and types of every member, see message.hpp);
///  - what recording writes to run.db: one `ts:<node>.<output>` column per
///    number of each recorded field, with the field's unit and frame in
///    run.db's `columns` table (visit_fields());
///  - the finite guard of commands and the value faults, which see the
///    recorded fields;
///  - field_table<T>(), a constexpr table of the fields for readers (tests,
///    docs, tools).
/// The type comes from the member. A struct used as a `std::vector` element
/// declares its own `fields()` (its record flags apply when the vector is
/// recorded with Record::kElements).
///
/// Older message types that declare `layout()` and `visit()` instead (see
/// message.hpp) still work; their recorded columns have no unit or frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "amflow/time.hpp"

namespace amflow {

/// What recording does with a field.
enum class Record : std::uint8_t {
  /// Its numbers are recorded: a scalar (floating, integer, bool), a Time
  /// (in s), Eigen::Vector3d (.x .y .z), Eigen::Quaterniond (.w .x .y .z),
  /// Eigen::VectorXd or std::vector<double> ([0], [1], ...).
  kValue,
  /// Not recorded: the stamp (it is the `t` column), pixels, raw buffers.
  kNo,
  /// A std::vector's number of elements, as the column `num_<name>` (unit "1").
  kCount,
  /// A std::vector of structs: its number of elements as `num_<name>`, then
  /// each element's recorded fields (the second element's get `#1`, ...).
  kElements,
};

/// The unit of a field whose unit is its port's (msgs::Scalar's value): an
/// output declares it with `NodeSpec::output<T>(name, doc, {.unit = "s"})`.
inline constexpr std::string_view kUnitOfPort = "(port)";

/// What a field means, declared beside it in its message's fields().
/// Units are SI, written as in the docs ("m", "m/s", "rad", "rad/s",
/// "m/s^2", "N", "N m", "s", "px"; "rad|m": rad for revolute joints, m for
/// prismatic ones); "1" for a dimensionless number (a unit quaternion's
/// components, a flag, a count); "" where the unit is not known
/// (kUnitOfPort: the port's).
struct FieldMeta {
  std::string_view unit{};  ///< unit of every component ("" if not known)
  /// The frame its components are expressed in ("world", "body", "imu",
  /// "lidar", "parent"), or for a rotation the pair it maps, "world_R_ee"
  /// (world_R_ee maps EE coordinates to world coordinates); "" if none.
  std::string_view frame{};
  Record record = Record::kValue;  ///< what recording does with it
};

/// One row of a message's field table (field_table<T>()).
struct FieldDesc {
  std::string_view name;   ///< as in fields(), e.g. "angular_velocity"
  std::string_view type;   ///< "float64", "Vector3d", "vector<float64>", ... (field_type_name)
  std::string_view unit;   ///< see FieldMeta
  std::string_view frame;  ///< see FieldMeta
  Record record = Record::kValue;
  /// A std::vector of structs: the element's fields; empty otherwise.
  std::span<const FieldDesc> elements{};
};

namespace detail {

template <class T>
struct IsStdVector : std::false_type {};
template <class E, class A>
struct IsStdVector<std::vector<E, A>> : std::true_type {};
template <class T>
struct IsStdArray : std::false_type {};
template <class E, std::size_t N>
struct IsStdArray<std::array<E, N>> : std::true_type {};
template <class T>
struct IsEigenMatrix : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsEigenMatrix<Eigen::Matrix<S, R, C, O, MR, MC>> : std::true_type {};
template <class T>
struct IsEigenQuaternion : std::false_type {};
template <class S, int O>
struct IsEigenQuaternion<Eigen::Quaternion<S, O>> : std::true_type {};

template <class T>
concept HasFields = requires(int& f) {
  T::fields(f);
};

/// Types whose numbers recording writes (Record::kValue).
template <class F>
inline constexpr bool kRecordable =
    std::is_arithmetic_v<F> || std::is_same_v<F, Time> || std::is_same_v<F, Eigen::Vector3d> ||
    std::is_same_v<F, Eigen::Quaterniond> || std::is_same_v<F, Eigen::VectorXd> ||
    std::is_same_v<F, std::vector<double>>;

/// A short name of a field type, for field tables.
template <class F>
constexpr std::string_view field_type_name() {
  if constexpr (std::is_same_v<F, bool>)
    return "bool";
  else if constexpr (std::is_same_v<F, float>)
    return "float32";
  else if constexpr (std::is_same_v<F, double>)
    return "float64";
  else if constexpr (std::is_enum_v<F>)
    return field_type_name<std::underlying_type_t<F>>();
  else if constexpr (std::is_integral_v<F>) {
    constexpr bool s = std::is_signed_v<F>;
    if constexpr (sizeof(F) == 1)
      return s ? "int8" : "uint8";
    else if constexpr (sizeof(F) == 2)
      return s ? "int16" : "uint16";
    else if constexpr (sizeof(F) == 4)
      return s ? "int32" : "uint32";
    else
      return s ? "int64" : "uint64";
  } else if constexpr (std::is_same_v<F, Time>)
    return "Time";
  else if constexpr (std::is_same_v<F, Eigen::Vector3d>)
    return "Vector3d";
  else if constexpr (std::is_same_v<F, Eigen::Quaterniond>)
    return "Quaterniond";
  else if constexpr (std::is_same_v<F, Eigen::VectorXd>)
    return "VectorXd";
  else if constexpr (IsEigenMatrix<F>::value)
    return "Eigen::Matrix";
  else if constexpr (std::is_same_v<F, std::string>)
    return "string";
  else if constexpr (std::is_same_v<F, std::vector<double>>)
    return "vector<float64>";
  else if constexpr (std::is_same_v<F, std::vector<float>>)
    return "vector<float32>";
  else if constexpr (std::is_same_v<F, std::vector<std::uint8_t>>)
    return "vector<uint8>";
  else if constexpr (IsStdVector<F>::value) {
    if constexpr (HasFields<typename F::value_type>)
      return "vector<struct>";
    else
      return "vector";
  } else if constexpr (IsStdArray<F>::value)
    return "array";
  else if constexpr (HasFields<F>)
    return "struct";
  else
    return "other";
}

// A constant-evaluated call of one of these reports the mistake in the
// compiler's error ("call to non-constexpr function ...").
inline void
error_a_recorded_field_must_be_a_number_Vector3d_Quaterniond_VectorXd_or_vector_of_double() {}
inline void error_Record_kCount_and_kElements_need_a_std_vector() {}
inline void error_Record_kElements_needs_a_vector_of_structs_with_their_own_fields() {}

/// Counts the fields of T (constexpr).
struct FieldCounter {
  std::size_t n = 0;
  template <class C, class M>
  constexpr void operator()(std::string_view, M C::*, FieldMeta = {}) {
    ++n;
  }
};

template <class T>
constexpr std::size_t field_count() {
  FieldCounter c;
  T::fields(c);
  return c.n;
}

template <class T>
constexpr auto make_field_table();

/// The field table of every type with fields(), one per binary.
template <class T>
inline constexpr auto kFieldTable = make_field_table<T>();

/// Fills a field table and checks each field's record flag against its type.
template <std::size_t N>
struct TableBuilder {
  std::array<FieldDesc, N> rows{};
  std::size_t n = 0;
  template <class C, class M>
  constexpr void operator()(std::string_view name, M C::*, FieldMeta meta = {}) {
    FieldDesc d{name, field_type_name<M>(), meta.unit, meta.frame, meta.record, {}};
    if (meta.record == Record::kValue && !kRecordable<M>)
      error_a_recorded_field_must_be_a_number_Vector3d_Quaterniond_VectorXd_or_vector_of_double();
    if constexpr (IsStdVector<M>::value) {
      if constexpr (HasFields<typename M::value_type>)
        d.elements = std::span<const FieldDesc>(kFieldTable<typename M::value_type>);
      else if (meta.record == Record::kElements)
        error_Record_kElements_needs_a_vector_of_structs_with_their_own_fields();
    } else if (meta.record == Record::kCount || meta.record == Record::kElements) {
      error_Record_kCount_and_kElements_need_a_std_vector();
    }
    rows[n++] = d;
  }
};

template <class T>
constexpr auto make_field_table() {
  TableBuilder<field_count<T>()> b;
  T::fields(b);
  return b.rows;
}

template <class T, class V>
struct RecordWalker;

/// Forwards the `v(name, value)` calls of an older type's visit().
template <class V>
struct ForwardVisit {
  V& v;
  template <class X>
  void operator()(std::string_view name, const X& x) {
    v(name, x, FieldMeta{});
  }
};

}  // namespace detail

/// The fields of message type `T` (which declares fields()), in declaration
/// order: a constexpr table, one per binary.
template <class T>
constexpr std::span<const FieldDesc> field_table() {
  static_assert(detail::HasFields<T>, "amflow: field_table<T>() needs T::fields()");
  return std::span<const FieldDesc>(detail::kFieldTable<T>);
}

/// Calls `v(name, value, meta)` for each recorded field of `m`, in order:
/// `value` is a const reference to the member (Record::kValue), or the
/// vector's size (Record::kCount and kElements, with `meta.record` saying
/// so), followed for kElements by each element's recorded fields. For a type
/// with `visit()` instead of fields(), its visit() calls are forwarded with
/// an empty FieldMeta.
template <class T, class V>
void visit_fields(const T& m, V& v) {
  if constexpr (detail::HasFields<T>) {
    (void)detail::kFieldTable<T>;  // checks the record flags at compile time
    detail::RecordWalker<T, V> w{m, v};
    T::fields(w);
  } else {
    detail::ForwardVisit<V> f{v};
    m.visit(f);
  }
}

namespace detail {

template <class T, class V>
struct RecordWalker {
  const T& m;
  V& v;
  template <class M>
  constexpr void operator()(std::string_view name, M T::*member, FieldMeta meta = {}) {
    const M& x = m.*member;
    if constexpr (kRecordable<M>) {
      if (meta.record == Record::kValue) v(name, x, meta);
    }
    if constexpr (IsStdVector<M>::value) {
      if (meta.record == Record::kCount || meta.record == Record::kElements)
        v(name, x.size(), meta);
      if constexpr (HasFields<typename M::value_type>)
        if (meta.record == Record::kElements)
          for (const auto& e : x) visit_fields(e, v);
    }
  }
};

}  // namespace detail

}  // namespace amflow
