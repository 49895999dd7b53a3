// Parameter values: validation against their declarations, and text.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "graph_internal.hpp"

namespace amflow {

namespace detail {

namespace {

std::string range_text(const ParamSpec& s) {
  const bool lo = std::isfinite(s.min), hi = std::isfinite(s.max);
  if (lo && hi) return "[" + fmt_double(s.min) + ", " + fmt_double(s.max) + "]";
  if (lo) return ">= " + fmt_double(s.min);
  if (hi) return "<= " + fmt_double(s.max);
  return "";
}

void check_range(const ParamSpec& s, double v, const YNode& n, const std::string& path) {
  if (v < s.min || v > s.max)
    throw ConfigurationError(n.loc(), path,
                             "value " + fmt_double(v) + " is out of range " + range_text(s) +
                                 (s.unit.empty() ? "" : " " + s.unit));
}

}  // namespace

int port_index(const std::vector<PortSpec>& ports, const std::string& name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> port_names(const std::vector<PortSpec>& ports) {
  std::vector<std::string> n;
  for (const auto& p : ports) n.push_back(p.name + " (" + std::string(p.type->name) + ")");
  return n;
}
std::vector<std::string> bare_names(const std::vector<PortSpec>& ports) {
  std::vector<std::string> n;
  for (const auto& p : ports) n.push_back(p.name);
  return n;
}

}  // namespace detail

using detail::check_range;

std::string param_to_string(const ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return fmt_double(d); }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const std::vector<double>& l) const {
      std::string s = "[";
      for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", " : "") + fmt_double(l[i]);
      return s + "]";
    }
  };
  return std::visit(V{}, v);
}

ParamValue convert_param(const ParamSpec& s, const YNode& n, const std::string& path) {
  switch (s.type) {
    case ParamType::kBool:
      return yaml_bool(n, path);
    case ParamType::kInt: {
      const auto v = yaml_int(n, path);
      check_range(s, static_cast<double>(v), n, path);
      return v;
    }
    case ParamType::kDouble: {
      const double v = yaml_double(n, path);
      check_range(s, v, n, path);
      return v;
    }
    case ParamType::kString: {
      const std::string& v = yaml_string(n, path);
      if (!s.choices.empty() && std::find(s.choices.begin(), s.choices.end(), v) == s.choices.end())
        throw ConfigurationError(n.loc(), path,
                                 "'" + v + "' is not a valid choice" + did_you_mean(v, s.choices) +
                                     "; valid: " + join(s.choices));
      return v;
    }
    case ParamType::kDoubleList: {
      if (!n.is_seq())
        throw ConfigurationError(n.loc(), path, "expected a list of numbers, got " + n.describe());
      std::vector<double> out;
      for (std::size_t i = 0; i < n.items().size(); ++i) {
        const std::string ip = path + "[" + std::to_string(i) + "]";
        const double v = yaml_double(n.items()[i], ip);
        check_range(s, v, n.items()[i], ip);
        out.push_back(v);
      }
      if (s.list_size >= 0 && static_cast<std::int64_t>(out.size()) != s.list_size)
        throw ConfigurationError(n.loc(), path,
                                 "expected " + std::to_string(s.list_size) + " numbers, got " +
                                     std::to_string(out.size()));
      return out;
    }
  }
  return {};
}

}  // namespace amflow
