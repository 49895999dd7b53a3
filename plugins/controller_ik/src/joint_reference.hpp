#pragma once
/// @file
/// The arm joint reference of the IK baseline: the IK's joint goal,
/// rate-limited, plus a bounded integral of the measured shortfall that
/// cancels the position servos' steady sag under gravity. Plain class, no
/// engine code.

#include <array>

#include "amflow/arm/arm_jacobian.hpp"

namespace amflow::ik {

/// Tuning of JointReference.
struct JointReferenceOptions {
  double max_speed = 3.0;      ///< rate limit of the reference, rad/s
  double integral_gain = 2.0;  ///< 1/s on (reference - measured); 0 disables it
  double max_offset = 0.15;    ///< |integral offset| limit per joint (anti-windup), rad
};

/// reference += clamp(goal - reference, +-max_speed dt);
/// offset = clamp(offset + k_i dt (reference - measured), +-max_offset);
/// command = clamp(reference + offset, joint limits).
/// @note real-time safe (fixed capacity arm::kMaxJacobianDof).
class JointReference {
 public:
  /// `lower`/`upper`: dof joint limits, rad. @throws std::invalid_argument if
  /// dof is not in [1, arm::kMaxJacobianDof].
  JointReference(int dof, const double* lower, const double* upper, JointReferenceOptions o = {});

  /// Starts the reference at `q` (dof values, rad; clamped to the limits),
  /// with no offset.
  void reset(const double* q);
  /// One update with the goal and the measured joints (dof values each, rad)
  /// over dt seconds. A non-finite measurement leaves that joint's offset
  /// unchanged.
  void update(const double* q_goal, const double* q_measured, double dt);

  int dof() const { return dof_; }
  /// The rate-limited goal, rad.
  const double* reference() const { return reference_.data(); }
  /// What to send to the servos, rad.
  const double* command() const { return command_.data(); }
  const double* offset() const { return offset_.data(); }

 private:
  static constexpr int kMax = arm::kMaxJacobianDof;
  int dof_;
  JointReferenceOptions o_;
  std::array<double, kMax> lower_{}, upper_{}, reference_{}, offset_{}, command_{};
};

}  // namespace amflow::ik
