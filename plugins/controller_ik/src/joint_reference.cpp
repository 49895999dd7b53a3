#include "joint_reference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace amflow::ik {

JointReference::JointReference(int dof, const double* lower, const double* upper,
                               JointReferenceOptions o)
    : dof_(dof), o_(o) {
  if (dof < 1 || dof > kMax)
    throw std::invalid_argument("JointReference: " + std::to_string(dof) +
                                " joints, expected 1 to " + std::to_string(kMax));
  std::copy_n(lower, dof, lower_.begin());
  std::copy_n(upper, dof, upper_.begin());
}

void JointReference::reset(const double* q) {
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    reference_[iu] = std::clamp(q[i], lower_[iu], upper_[iu]);
    offset_[iu] = 0.0;
    command_[iu] = reference_[iu];
  }
}

void JointReference::update(const double* q_goal, const double* q_measured, double dt) {
  const double step = o_.max_speed * dt;
  for (int i = 0; i < dof_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    reference_[iu] += std::clamp(q_goal[i] - reference_[iu], -step, step);
    if (std::isfinite(q_measured[i]))
      offset_[iu] =
          std::clamp(offset_[iu] + o_.integral_gain * dt * (reference_[iu] - q_measured[i]),
                     -o_.max_offset, o_.max_offset);
    command_[iu] = std::clamp(reference_[iu] + offset_[iu], lower_[iu], upper_[iu]);
  }
}

}  // namespace amflow::ik
