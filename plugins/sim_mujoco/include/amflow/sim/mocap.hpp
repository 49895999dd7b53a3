#pragma once
/// @file
/// Motion capture of the base (noise + latency) and arm joint encoders
/// (quantisation + noise).

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "amflow/msgs/joint_state.hpp"
#include "amflow/msgs/pose.hpp"
#include "amflow/rng.hpp"

namespace amflow::sim {

/// Defaults: an OptiTrack/Vicon-class room tracking a rigid marker set.
struct MocapParams {
  double rate = 100.0;           ///< Hz (typical streaming rate to a vehicle)
  double position_std = 0.5e-3;  ///< m per axis (sub-millimetre marker fits)
  /// Orientation std per axis, rad (0.1 deg: a ~0.3 m marker span).
  double orientation_std = 0.1 * 3.14159265358979323846 / 180.0;
  /// Capture-to-delivery latency, s (camera exposure + processing + network).
  double latency = 0.010;
};

/// Samples the base pose with noise and delivers it `latency` later; the
/// message's stamp is the capture time. The delay line is a fixed ring sized
/// from latency * rate: no allocation after construction (a capture that
/// finds it full drops the oldest, which only happens if deliver() is not
/// called).
class MocapModel {
 public:
  MocapModel(const MocapParams& p, std::uint64_t seed);
  /// Captures the true pose at `t` (world_T_base).
  void capture(Time t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q);
  /// The oldest capture whose delivery time (stamp + latency) is <= now, if any.
  std::optional<msgs::Pose> deliver(Time now);
  const MocapParams& params() const { return p_; }

 private:
  MocapParams p_;
  Rng rng_;
  std::vector<msgs::Pose> ring_;
  std::size_t head_ = 0, count_ = 0;
};

/// Joint encoders. Defaults: a 12-bit magnetic encoder (Dynamixel XM430:
/// 4096 counts/rev) read over the servo bus.
struct EncoderParams {
  double rate = 100.0;           ///< Hz (bus sync-read of 4 servos)
  double counts_per_rev = 4096;  ///< quantisation
  double position_std = 0.0;     ///< rad, extra noise beyond quantisation
  double velocity_std = 0.01;    ///< rad/s (the servo's own finite-difference velocity)
};

class EncoderModel {
 public:
  EncoderModel(const EncoderParams& p, std::uint64_t seed) : p_(p), rng_(seed) {}
  /// A measurement of the true joint positions and velocities.
  void sample(Time t, const double* q, const double* qd, int n, msgs::JointState& out);
  /// Position resolution, rad.
  double resolution() const;
  const EncoderParams& params() const { return p_; }

 private:
  EncoderParams p_;
  Rng rng_;
};

}  // namespace amflow::sim
