#pragma once
// Number formatting for generated MJCF (internal to sim_core): full double
// precision, so a generated model reproduces the values it was given.
#include <Eigen/Core>
#include <sstream>
#include <string>

namespace amflow::sim::mjcf {

inline std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

inline std::string vec(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

}  // namespace amflow::sim::mjcf
