#pragma once
/// @file
/// A Livox Mid-360-like LiDAR by mj_ray: non-repetitive pattern, per-point
/// time offsets across the scan, range noise, dropouts; the vehicle's own
/// geoms (group kVehicleGeomGroup) are not seen.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "amflow/msgs/point_cloud.hpp"
#include "amflow/rng.hpp"

namespace amflow::sim {

/// Defaults: Livox Mid-360 datasheet (200 000 points/s, 10 Hz frames, FOV
/// 360 x (-7..52) deg, range 0.1-40 m at 10% reflectivity, range precision
/// <= 2 cm 1-sigma, 4 laser lines).
struct LidarParams {
  double rate = 10.0;                                            ///< scans per second, Hz
  int points_per_scan = 20000;                                   ///< 200 kpts/s / 10 Hz
  double elevation_min = -7.0 * 3.14159265358979323846 / 180.0;  ///< rad, sensor frame
  double elevation_max = 52.0 * 3.14159265358979323846 / 180.0;  ///< rad
  double range_min = 0.1;                                        ///< m (blind zone)
  double range_max = 40.0;                                       ///< m
  double range_std = 0.02;                                       ///< m, 1 sigma
  /// Random loss probability of a return that is in range (dark or grazing
  /// surfaces, multipath): 2%, a choice; out-of-range rays never return.
  double dropout = 0.02;
  int lines = 4;
  /// Azimuth revolutions per scan of the scan head; with the incommensurate
  /// elevation oscillation the pattern never repeats and coverage grows with
  /// integration time, the property Livox calls non-repetitive.
  double revolutions_per_scan = 10.0;
};

class Lidar {
 public:
  /// `site` is the sensor frame (x forward, z up of the sensor).
  Lidar(const mjModel* m, int site, const LidarParams& p, std::uint64_t seed);

  /// Casts the rays of the points whose times fall in [t, t + dt), with the
  /// kinematics in `d` (call after the position stage, once per step).
  /// Returns true when a scan completed; then scan() holds it.
  bool advance(const mjData* d, Time t, double dt);
  /// The last completed scan.
  const msgs::PointCloud& scan() const { return done_; }
  /// One whole scan at the frozen state in `d` (benchmarks and tests).
  void scan_now(const mjData* d, Time t, msgs::PointCloud& out);
  /// Unit direction of point k of scan s, sensor frame; `line` gets its
  /// laser and `azimuth` its azimuth in [0, 2 pi) if not null.
  Eigen::Vector3d direction(std::int64_t s, int k, std::uint8_t* line,
                            double* azimuth = nullptr) const;
  const LidarParams& params() const { return p_; }

  /// Distance along a unit world ray from the sensor origin to the nearest
  /// visible geom outside the vehicle group, or -1; what mj_ray with the
  /// same filter returns, only faster (azimuth bins built by prepare()).
  double ray(const mjData* d, const mjtNum origin[3], const mjtNum vec[3], double azimuth,
             int* geom) const;
  /// Rebuilds the azimuth bins for the geoms' current poses.
  void prepare(const mjData* d);

 private:
  void cast(const mjData* d, std::int64_t s, int k, msgs::PointCloud& out);
  static constexpr int kBins = 256;

  const mjModel* m_;
  int site_;
  LidarParams p_;
  Rng rng_;
  std::int64_t period_ns_;
  std::int64_t next_ = 0;  ///< global index of the next point to cast
  mjtByte groups_[mjNGROUP];
  msgs::PointCloud building_, done_;
  std::vector<int> candidates_;         ///< geoms the LiDAR can see
  std::vector<int> always_;             ///< planes, geoms around the sensor
  std::vector<std::vector<int>> bins_;  ///< per azimuth bin: geoms to test
};

}  // namespace amflow::sim
