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
  template <class L>
  static void layout(L& l) {
    l("stamp", &BaseState::stamp);
    l("p", &BaseState::p);
    l("v", &BaseState::v);
    l("eta", &BaseState::eta);
    l("omega", &BaseState::omega);
    l("flags", &BaseState::flags);
  }
  template <class V>
  void visit(V& v_) const {
    v_("p", p);
    v_("v", v);
    v_("eta", eta);
    v_("omega", omega);
    v_("flags", flags);
  }
};

}  // namespace amflow::msgs
