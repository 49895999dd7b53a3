#pragma once
#include <cstdint>

#include "amflow/message.hpp"

namespace amflow::msgs {

/// State of the floating base as the controllers use it (the paper's
/// x = [p, v, eta, omega]).
struct BaseState {
  static constexpr std::string_view kTypeName = "amflow.msgs.BaseState";
  /// Bits of `flags`.
  enum Flag : std::uint32_t {
    kUnreliable = 1u << 0,  ///< do not trust (e.g. estimator lost or not initialised)
    kDegenerate = 1u << 1,  ///< some direction is poorly observed
  };
  Time stamp;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< position of the base in world, m
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< velocity in world, m/s
  /// Euler angles (roll, pitch, yaw), ZYX convention: R = Rz(yaw) Ry(pitch) Rx(roll), rad.
  Eigen::Vector3d eta = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  ///< angular velocity in body frame, rad/s
  std::uint32_t flags = 0;
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &BaseState::stamp, {.unit = "s", .record = Record::kNo});
    f("p", &BaseState::p, {.unit = "m", .frame = "world"});
    f("v", &BaseState::v, {.unit = "m/s", .frame = "world"});
    f("eta", &BaseState::eta, {.unit = "rad", .frame = "world_R_body"});
    f("omega", &BaseState::omega, {.unit = "rad/s", .frame = "body"});
    f("flags", &BaseState::flags, {.unit = "1"});
  }
};

}  // namespace amflow::msgs
