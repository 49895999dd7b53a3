#pragma once
/// @file
/// Wind: a steady wind plus Dryden-like turbulence (seeded), applied to the
/// vehicle as a quadratic drag force.

#include <Eigen/Geometry>

#include "amflow/rng.hpp"

namespace amflow::sim {

struct WindParams {
  /// Steady wind and gusts on; off: still air (the drag of the vehicle's own
  /// motion is applied either way).
  bool enabled = false;
  /// Steady wind velocity, world frame, m/s. 3 m/s from the west is a
  /// "gentle breeze" (Beaufort 2), what a calm outdoor test day looks like.
  Eigen::Vector3d steady{3.0, 0.0, 0.0};
  /// Wind speed at 20 ft (6.1 m), m/s, setting the turbulence intensity of
  /// the MIL-F-8785C low-altitude Dryden model: sigma_w = 0.1 W20.
  double w20 = 4.0;
  /// Altitude used for the Dryden scales, m (the task is at ~1.3 m; the
  /// model's formulas are clamped at 10 ft = 3.05 m where they are valid).
  double altitude = 1.3;
  /// Drag: F = 0.5 rho Cd A |v_rel| v_rel. Frontal area of a 550 mm frame
  /// with arm and battery seen from the side ~0.06 m^2, Cd ~1.0 (bluff body).
  double air_density = 1.225;  ///< kg/m^3, ISA sea level
  double drag_coefficient = 1.0;
  double area = 0.06;  ///< m^2
};

/// Dryden-like gusts: each axis a first-order Gauss-Markov process with the
/// MIL-F-8785C low-altitude length scales and intensities, advected at the
/// mean wind speed, discretised exactly (so the stationary std is sigma for
/// any step). This matches Dryden's longitudinal form; the lateral/vertical
/// second-order forms are approximated by first order.
class Wind {
 public:
  Wind(const WindParams& p, std::uint64_t seed);
  /// Advances the gusts by dt, s.
  void step(double dt);
  /// Total wind velocity (steady + gust), world, m/s.
  Eigen::Vector3d velocity() const;
  /// Drag force on a body moving at v_body (world, m/s), world, N.
  Eigen::Vector3d drag_force(const Eigen::Vector3d& v_body) const;
  /// Stationary gust std (u, v, w), m/s, and length scales, m.
  const Eigen::Vector3d& sigma() const { return sigma_; }
  const Eigen::Vector3d& length_scale() const { return length_; }
  const WindParams& params() const { return p_; }

 private:
  WindParams p_;
  Rng rng_;
  Eigen::Vector3d sigma_, length_, gust_ = Eigen::Vector3d::Zero();
};

}  // namespace amflow::sim
