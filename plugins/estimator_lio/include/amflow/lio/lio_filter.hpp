#pragma once
/// @file
/// The LiDAR-inertial odometry: static initialisation, IMU propagation,
/// per-scan undistortion, downsampling, IEKF scan-to-map update and map
/// insertion, with the IMU-rate prediction the node publishes. No engine
/// code; times are seconds on the IMU's clock.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "amflow/lio/imu_gate.hpp"
#include "amflow/lio/imu_propagation.hpp"
#include "amflow/lio/scan_matcher.hpp"
#include "amflow/lio/state.hpp"
#include "amflow/lio/static_init.hpp"
#include "amflow/lio/undistort.hpp"
#include "amflow/lio/voxel_filter.hpp"
#include "amflow/lio/voxel_map.hpp"

namespace amflow::lio {

struct LioOptions {
  ImuNoise noise;
  MatchOptions match;
  VoxelMapOptions map;
  StaticInitOptions init;
  ImuGateOptions imu_gate;  ///< IMU shock gate (imu_gate.hpp)
  double scan_leaf = 0.5;  ///< m, downsampling voxel of each scan
  double blind = 0.3;      ///< m, closer returns are dropped
  double max_range = 60.0;
  std::size_t max_scan_points = 40000;  ///< larger scans are truncated (sizes the buffers)
  Eigen::Matrix3d R_IL = Eigen::Matrix3d::Identity();  ///< imu_R_lidar
  Eigen::Vector3d t_IL = Eigen::Vector3d::Zero();      ///< LiDAR origin in the IMU frame, m
  /// s added to LiDAR stamps to put them on the IMU clock.
  double lidar_time_offset = 0.0;
  double gravity = 9.81;                                       ///< m/s^2
  Eigen::Vector3d initial_position = Eigen::Vector3d::Zero();  ///< IMU in world, m
  double initial_yaw = 0.0;                                    ///< rad
  /// Initial standard deviations (after the static initialisation).
  double init_attitude_std = 1e-3, init_yaw_std = 1e-3, init_position_std = 1e-3;
  double init_velocity_std = 0.05, init_gyro_bias_std = 2e-3;
  /// Accelerometer bias std at start; it also sets the prior of the gravity
  /// direction (a horizontal bias and a tilt look the same at rest). 0.03
  /// m/s^2 (3 mg), a little below the simulated IMU's 5 mg turn-on bias:
  /// the task hovers without turning, where the pair stays unobservable,
  /// and a looser prior lets weakly constrained LiDAR directions move it
  /// (docs/estimation.md: outdoor peg-in-hole and flights for 0.01-0.05).
  double init_accel_bias_std = 0.03;
  double init_extrinsic_rot_std = 0.01, init_extrinsic_pos_std = 0.01;
  double max_imu_gap = 0.05;    ///< s; a longer gap is flagged (propagation continues)
  /// Across a longer IMU gap the held sample's motion is a guess: the
  /// covariance grows by what the vehicle could have done meanwhile
  /// (attitude: gap_rate_std x gap, velocity: gap_accel_std x gap,
  /// position: gap_accel_std x gap^2 / 2), so the next scans may correct
  /// it fully; and the scans that end before gap_settle_time after it
  /// correct the state without entering the map (a scan placed with a wrong
  /// pose would stay in the map and hold the state wrong), the state
  /// flagged unreliable meanwhile.
  double gap_rate_std = 0.3;    ///< rad/s
  double gap_accel_std = 2.0;   ///< m/s^2
  double gap_settle_time = 0.3;  ///< s
  double max_scan_wait = 0.15;  ///< s the filter waits for a scan covering buffered IMU
  double scan_timeout = 0.5;    ///< s without a good update: unreliable
  /// Output in the gravity-aligned world: rotate the map frame about the
  /// initial position so the estimated gravity points down (see docs).
  bool align_gravity = true;
};

/// Health of the last scan update and counters since the start.
struct LioHealth {
  UpdateSummary last;
  int scan_points = 0, downsampled_points = 0;
  double last_update_time = -1.0;  ///< s, IMU clock, of the last applied update
  std::uint64_t scans = 0, scans_dropped = 0, scans_rejected = 0, degenerate_scans = 0;
  std::uint64_t imu_gaps = 0, imu_out_of_order = 0;
  std::uint64_t imu_shocks = 0;  ///< samples the shock gate held (imu_gate.hpp)
  std::uint64_t scans_not_mapped = 0;  ///< used for the state, kept out of the map (after a gap)
  bool gap_since_update = false;
};

class LioFilter {
 public:
  /// @throws std::invalid_argument for invalid options (the message names the field).
  explicit LioFilter(const LioOptions& o);

  /// Feeds one IMU sample (in time order; older ones are dropped and counted).
  /// @note real-time safe after the first scans.
  void add_imu(const ImuSample& s);
  /// Feeds a scan: `stamp` = its first point's time (LiDAR clock), points in
  /// the LiDAR frame measured at stamp + offsets[i]. Copied; processed once
  /// the IMU covers its end. @note real-time safe (a full queue drops the oldest).
  void add_scan(double stamp, double duration, const std::vector<Eigen::Vector3f>& points,
                const std::vector<float>& offsets);

  /// Sets the initial position (IMU in world, m) and yaw (rad) used when
  /// the static initialisation completes; ignored afterwards.
  void set_initial_pose(const Eigen::Vector3d& p, double yaw) {
    if (initialized_) return;
    o_.initial_position = p;
    o_.initial_yaw = yaw;
  }
  bool initialized() const { return initialized_; }
  /// The filter state at filter_time() (map frame) and its covariance.
  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  double filter_time() const { return t_; }
  /// The state propagated to the latest IMU sample, in the output (world) frame.
  const State& output() const { return out_; }
  double output_time() const { return t_latest_; }
  /// Body angular velocity of the latest sample, bias removed, rad/s.
  Eigen::Vector3d omega() const { return last_gyro_ - x_.bg; }
  /// True when the output should not be trusted (see LioHealth and docs).
  bool unreliable() const;
  bool degenerate() const { return health_.last.degenerate; }
  const LioHealth& health() const { return health_; }
  const VoxelMap& map() const { return map_; }
  /// world_R_map of the output (identity without align_gravity).
  const Eigen::Matrix3d& world_R_map() const { return world_R_map_; }
  /// The map's points in the output (world) frame, the frame of output():
  /// `out` is cleared and filled. Allocates: not for the real-time path.
  void map_in_world(std::vector<Eigen::Vector3f>& out) const;
  /// Scans processed since the last call (for the node's health output).
  bool take_scan_done() {
    const bool d = scan_done_;
    scan_done_ = false;
    return d;
  }

 private:
  struct PendingScan {
    double t_start = 0.0, t_end = 0.0;
    std::vector<Eigen::Vector3f> points;
    std::vector<float> offsets;
  };
  void initialize(const StaticInitResult& r, const ImuSample& last);
  void process();
  void advance_to(double t, ScanMotion* motion);  // propagates x_, P_ with the held sample
  void process_scan(PendingScan& s);
  void refresh_output();

  LioOptions o_;
  StaticInitializer init_;
  ImuGate gate_;
  bool initialized_ = false;
  State x_;
  Covariance P_ = Covariance::Zero();
  double t_ = 0.0;              // filter time
  ImuSample held_;              // the sample in effect at t_
  std::vector<ImuSample> imu_;  // samples after t_, in order (bounded by max_scan_wait)
  std::size_t imu_head_ = 0;
  double t_latest_ = -1e300;
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
  std::array<PendingScan, 3> scans_;
  std::size_t scan_head_ = 0, scan_count_ = 0;
  ScanMotion motion_;
  std::vector<Eigen::Vector3f> undistorted_, downsampled_, world_;
  VoxelFilter filter_;
  VoxelMap map_;
  LioHealth health_;
  State out_, pred_;
  double t_pred_ = 0.0;
  std::uint64_t version_ = 0, pred_version_ = ~0ull;
  Eigen::Matrix3d world_R_map_ = Eigen::Matrix3d::Identity();
  bool scan_done_ = false;
  double settle_until_ = -1e300;  // scans ending before: kept out of the map (after a gap)
};

}  // namespace amflow::lio
