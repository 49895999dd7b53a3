#pragma once
/// @file
/// Geometry of the fully actuated hexarotor and the allocation of a commanded
/// wrench to its six rotor thrusts (matrix pseudo-inverse, gravity
/// compensation, thrust saturation, first-order motor lag).
///
/// Frames: world z-up ENU; body x forward, y left, z up, origin at the base
/// body's frame origin, the centre of the rotor hubs (the base link's centre
/// of mass is offset from it to balance the arm: see balanced_base_com).

#include <Eigen/Core>
#include <array>

namespace amflow::sim {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Design numbers of the hexarotor. Every default is a design choice with its
/// reasoning next to it; this struct is the one source of the rotor geometry:
/// the MJCF rotor sites and the allocation matrix are both built from it.
struct HexarotorParams {
  /// Hub distance from the centre, m. A 550 mm motor-to-motor frame (DJI
  /// F550 / Tarot 650 class) carries 10-11 inch propellers with clearance.
  double arm_length = 0.275;
  /// Height of the rotor hubs above the base origin, m (motors on top of the arms).
  double rotor_height = 0.03;
  /// Tilt of each thrust axis about its radial arm, rad, alternating +/-.
  /// 25 deg sits in the 20-30 deg band of fully actuated tilted hexarotors
  /// (Rajappa et al., ICRA 2015 use ~20-35 deg): it buys ~40% of the hover
  /// thrust as lateral authority for a cos(25 deg) = 0.91 hover efficiency.
  double tilt = 25.0 * 3.14159265358979323846 / 180.0;
  /// Rotor drag-torque to thrust ratio k_m / k_f, m. 0.016 m is typical of
  /// 10 inch carbon propellers (static test-stand data of the T-Motor class).
  double drag_to_thrust = 0.016;
  /// Thrust limits per rotor, N. Propellers are unidirectional: the lower
  /// bound is the idle thrust (ESC minimum), the upper one ~1.5 kgf, the
  /// static thrust of a 3110-class motor on a 10 inch prop at 6S.
  double thrust_min = 0.5;
  double thrust_max = 15.0;
  /// First-order motor + propeller time constant, s (30 ms: measured step
  /// responses of 10 inch props are 20-50 ms).
  double motor_time_constant = 0.03;
  /// Mass of the base link (frame, 6 motors, 6S 5 Ah battery, Mid-360 LiDAR,
  /// onboard computer), kg. With the 0.6 kg arm: ~3.9 kg total.
  double base_mass = 3.2;
  /// Principal inertia of the base link, kg m^2: six 0.1 kg motors at 0.275 m
  /// give 0.045 about z (half about x, y), plus a 2.6 kg central stack of
  /// radius 0.12 m (0.019 about z, 0.012 about x, y).
  Eigen::Vector3d base_inertia{0.035, 0.035, 0.064};
};

/// One rotor in the body frame.
struct Rotor {
  Eigen::Vector3d position;  ///< hub, m, body frame
  Eigen::Vector3d axis;      ///< unit thrust direction, body frame
  int spin = 1;              ///< +1: the drag torque acts along +axis, -1: along -axis
};

/// The six rotors: hub i at azimuth i * 60 deg, thrust axis tilted by
/// (-1)^i * tilt about the radial direction, spins alternating.
std::array<Rotor, 6> hexarotor_rotors(const HexarotorParams& p);

/// Maps rotor thrusts to a body wrench and back, with gravity compensation and
/// a saturation policy.
///
/// Saturation policy: the thrusts are t = t_g + s * t_c, where t_g holds the
/// vehicle against gravity (force and the moment of gravity about the base
/// origin) and t_c realises the command. The largest s in [0, 1] that keeps
/// every rotor in [thrust_min, thrust_max] is used, so the commanded wrench
/// keeps its direction and only loses magnitude, and hover has priority. If
/// even t_g is infeasible each thrust is clamped.
class Allocation {
 public:
  explicit Allocation(const HexarotorParams& params = {});

  /// A: body wrench [F (N, body); M (N m, body, about the base origin)] = A * t.
  const Matrix6d& matrix() const { return a_; }
  /// Pseudo-inverse of A (A is square and full rank: its inverse).
  const Matrix6d& pseudo_inverse() const { return a_pinv_; }
  const HexarotorParams& params() const { return params_; }
  const std::array<Rotor, 6>& rotors() const { return rotors_; }

  /// Unconstrained thrusts that produce `wrench_body`, N.
  Vector6d thrusts_for(const Vector6d& wrench_body) const { return a_pinv_ * wrench_body; }
  /// Body wrench produced by `thrusts`.
  Vector6d wrench_of(const Vector6d& thrusts) const { return a_ * thrusts; }

  struct Result {
    Vector6d thrusts = Vector6d::Zero();  ///< N, within the limits
    double scale = 1.0;                   ///< s of the policy, 1 if unsaturated
    bool saturated = false;
  };
  /// Thrusts for a command.
  /// @param f_world   force besides gravity, world frame, N (the MPC's v' = f/m)
  /// @param tau_body  torque about the centre of mass, body frame, N m
  /// @param R_wb      world_R_body
  /// @param mass      total mass carried (vehicle + arm), kg
  /// @param com_body  centre of mass of the whole vehicle, body frame, m
  /// @param gravity   magnitude of gravity, m/s^2
  Result allocate(const Eigen::Vector3d& f_world, const Eigen::Vector3d& tau_body,
                  const Eigen::Matrix3d& R_wb, double mass, const Eigen::Vector3d& com_body,
                  double gravity) const;

 private:
  HexarotorParams params_;
  std::array<Rotor, 6> rotors_;
  Matrix6d a_, a_pinv_;
};

/// First-order lag of the six motors: T' = (T_cmd - T) / tau, discretised
/// exactly for a constant command over a step.
class MotorBank {
 public:
  explicit MotorBank(double time_constant) : tau_(time_constant) {}
  void reset(const Vector6d& thrusts) { thrust_ = thrusts; }
  /// Advances by dt (s) toward `command` (N); returns the new thrusts.
  const Vector6d& step(const Vector6d& command, double dt);
  const Vector6d& thrusts() const { return thrust_; }

 private:
  double tau_;
  Vector6d thrust_ = Vector6d::Zero();
};

}  // namespace amflow::sim
