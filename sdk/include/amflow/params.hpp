#pragma once
/// @file
/// Typed node parameters: declared once with type, default, range or choices
/// and a doc string; the engine validates YAML values against the declaration.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace amflow {

/// The value types a parameter may have.
enum class ParamType { kBool, kInt, kDouble, kString, kDoubleList };

/// Name of a parameter type as written in docs and errors ("double", ...).
inline const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::kBool:
      return "bool";
    case ParamType::kInt:
      return "int";
    case ParamType::kDouble:
      return "double";
    case ParamType::kString:
      return "string";
    case ParamType::kDoubleList:
      return "list of double";
  }
  return "?";
}

/// A parameter value; the alternative matches ParamType's order.
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

/// C++ type to ParamType.
template <class T>
struct ParamTraits;
template <>
struct ParamTraits<bool> {
  static constexpr ParamType kType = ParamType::kBool;
};
template <>
struct ParamTraits<std::int64_t> {
  static constexpr ParamType kType = ParamType::kInt;
};
template <>
struct ParamTraits<int> {
  static constexpr ParamType kType = ParamType::kInt;
};
template <>
struct ParamTraits<double> {
  static constexpr ParamType kType = ParamType::kDouble;
};
template <>
struct ParamTraits<std::string> {
  static constexpr ParamType kType = ParamType::kString;
};
template <>
struct ParamTraits<std::vector<double>> {
  static constexpr ParamType kType = ParamType::kDoubleList;
};

/// Declaration of one parameter.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kDouble;
  std::string doc;
  std::string unit;                                       ///< SI unit, "" if dimensionless
  std::optional<ParamValue> default_value;                ///< none: the parameter is required
  double min = -std::numeric_limits<double>::infinity();  ///< numbers and list elements
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  ///< strings: the allowed values (empty: any)
  std::int64_t list_size = -1;       ///< lists: required length (-1: any)
};

/// Fluent setter returned by NodeSpec::param().
class ParamBuilder {
 public:
  explicit ParamBuilder(ParamSpec& s) : s_(&s) {}
  /// Inclusive range for numbers (and each element of a list).
  ParamBuilder& range(double lo, double hi) {
    s_->min = lo;
    s_->max = hi;
    return *this;
  }
  ParamBuilder& min(double lo) {
    s_->min = lo;
    return *this;
  }
  ParamBuilder& max(double hi) {
    s_->max = hi;
    return *this;
  }
  /// The only values a string parameter may take.
  ParamBuilder& choices(std::vector<std::string> c) {
    s_->choices = std::move(c);
    return *this;
  }
  /// Required length of a list parameter.
  ParamBuilder& size(std::int64_t n) {
    s_->list_size = n;
    return *this;
  }
  ParamBuilder& unit(std::string u) {
    s_->unit = std::move(u);
    return *this;
  }
  /// Makes the parameter required (no default).
  ParamBuilder& required() {
    s_->default_value.reset();
    return *this;
  }

 private:
  ParamSpec* s_;
};

}  // namespace amflow
