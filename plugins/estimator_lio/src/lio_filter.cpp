#include "amflow/lio/lio_filter.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "amflow/math/rotation.hpp"

namespace amflow::lio {
namespace {

void require(bool ok, const char* field, const char* why) {
  if (!ok) throw std::invalid_argument(std::string("LioOptions.") + field + ": " + why);
}

}  // namespace

LioFilter::LioFilter(const LioOptions& o)
    : o_(o), init_(o.init), gate_(o.imu_gate), filter_(o.scan_leaf, o.max_scan_points), map_(o.map) {
  require(o.scan_leaf > 0, "scan_leaf", "must be > 0 m");
  require(o.max_range > o.blind && o.blind >= 0, "max_range", "must exceed blind >= 0");
  require(o.gravity > 0, "gravity", "must be > 0 m/s^2");
  require(o.match.num_neighbours >= 3 && o.match.num_neighbours <= kMaxNeighbours,
          "match.num_neighbours", "must be in [3, 8]");
  require(o.match.max_iterations >= 1, "match.max_iterations", "must be >= 1");
  require(o.match.point_noise > 0, "match.point_noise", "must be > 0 m");
  require(o.match.plane_fit_noise >= 0, "match.plane_fit_noise", "must be >= 0");
  require(o.max_scan_points > 0, "max_scan_points", "must be > 0");
  require(o.gap_rate_std >= 0 && o.gap_accel_std >= 0, "gap_rate_std",
          "gap_rate_std and gap_accel_std must be >= 0");
  require(o.gap_settle_time >= 0, "gap_settle_time", "must be >= 0 s");
  imu_.reserve(1024);
  for (auto& s : scans_) {
    s.points.reserve(o.max_scan_points);
    s.offsets.reserve(o.max_scan_points);
  }
  motion_.reserve(256);
  undistorted_.reserve(o.max_scan_points);
  downsampled_.reserve(o.max_scan_points);
  world_.reserve(o.max_scan_points);
}

void LioFilter::initialize(const StaticInitResult& r, const ImuSample& last) {
  x_ = State{};
  x_.R = math::euler_zyx_to_rotation({r.roll, r.pitch, o_.initial_yaw});
  // initial_position is the IMU's; velocity zero at rest.
  x_.p = o_.initial_position;
  x_.R_IL = o_.R_IL;
  x_.t_IL = o_.t_IL;
  x_.bg = r.gyro_bias;
  x_.g = Eigen::Vector3d(0.0, 0.0, -o_.gravity);
  P_.setZero();
  auto set = [&](int i, int n, double sd) { P_.block(i, i, n, n).diagonal().setConstant(sd * sd); };
  set(idx::kRot, 2, o_.init_attitude_std);
  P_(idx::kRot + 2, idx::kRot + 2) = o_.init_yaw_std * o_.init_yaw_std;
  set(idx::kPos, 3, o_.init_position_std);
  set(idx::kVel, 3, o_.init_velocity_std);
  set(idx::kBg, 3, o_.init_gyro_bias_std);
  // At rest the mean specific force fixes -R0^T g + b_a: a horizontal
  // accelerometer bias is indistinguishable from a tilt of gravity in the
  // map frame (the frame R0 defines). Their prior is therefore one
  // correlated pair: dg ~ N(0, (sigma_ba / |g|)^2 I2) and
  // db_a = R0^T G dg (+ an independent part along gravity), so the data at
  // rest is reproduced whatever dg, and motion (yaw) later tells them apart.
  {
    const double st = o_.init_accel_bias_std / o_.gravity;  // rad
    const Eigen::Matrix<double, 3, 2> J = x_.R.transpose() * s2_plus_jacobian(x_.g);
    const Eigen::Vector3d uz = x_.R.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Matrix2d Pgg = Eigen::Matrix2d::Identity() * st * st;
    P_.block<2, 2>(idx::kGrav, idx::kGrav) = Pgg;
    P_.block<3, 2>(idx::kBa, idx::kGrav) = J * Pgg;
    P_.block<2, 3>(idx::kGrav, idx::kBa) = (J * Pgg).transpose();
    P_.block<3, 3>(idx::kBa, idx::kBa) =
        J * Pgg * J.transpose() +
        o_.init_accel_bias_std * o_.init_accel_bias_std * uz * uz.transpose() +
        1e-8 * Eigen::Matrix3d::Identity();
  }
  if (o_.match.estimate_extrinsic) {
    set(idx::kExtRot, 3, o_.init_extrinsic_rot_std);
    set(idx::kExtPos, 3, o_.init_extrinsic_pos_std);
  }
  t_ = last.t;
  held_ = last;
  imu_.clear();
  imu_head_ = 0;
  initialized_ = true;
  ++version_;
  refresh_output();
}

void LioFilter::add_imu(const ImuSample& raw) {
  if (!raw.gyro.allFinite() || !raw.accel.allFinite() || !std::isfinite(raw.t)) {
    ++health_.imu_out_of_order;  // unusable sample: counted with the out-of-order ones
    return;
  }
  if (t_latest_ > -1e299) {
    if (raw.t <= t_latest_) {
      ++health_.imu_out_of_order;
      return;
    }
    if (raw.t - t_latest_ > o_.max_imu_gap) {
      ++health_.imu_gaps;
      health_.gap_since_update = true;
      if (initialized_) {
        const double g = raw.t - t_latest_;
        const double sr = o_.gap_rate_std * g, sv = o_.gap_accel_std * g,
                     sp = 0.5 * o_.gap_accel_std * g * g;
        P_.block<3, 3>(idx::kRot, idx::kRot).diagonal().array() += sr * sr;
        P_.block<3, 3>(idx::kVel, idx::kVel).diagonal().array() += sv * sv;
        P_.block<3, 3>(idx::kPos, idx::kPos).diagonal().array() += sp * sp;
        settle_until_ = raw.t + o_.gap_settle_time;
      }
    }
  }
  const ImuSample s = gate_.filter(raw);
  health_.imu_shocks = gate_.rejected();
  t_latest_ = s.t;
  last_gyro_ = s.gyro;
  if (!initialized_) {
    if (init_.add(s)) initialize(init_.result(), s);
    return;
  }
  imu_.push_back(s);
  process();
  refresh_output();
}

void LioFilter::add_scan(double stamp, double duration, const std::vector<Eigen::Vector3f>& points,
                         const std::vector<float>& offsets) {
  if (!initialized_ || points.size() != offsets.size()) return;
  if (scan_count_ == scans_.size()) {  // the oldest waited too long
    scan_head_ = (scan_head_ + 1) % scans_.size();
    --scan_count_;
    ++health_.scans_dropped;
  }
  PendingScan& s = scans_[(scan_head_ + scan_count_) % scans_.size()];
  ++scan_count_;
  s.t_start = stamp + o_.lidar_time_offset;
  s.t_end = s.t_start + std::max(duration, 0.0);
  s.points.clear();
  s.offsets.clear();
  const float b2 = static_cast<float>(o_.blind * o_.blind);
  const float r2 = static_cast<float>(o_.max_range * o_.max_range);
  for (std::size_t i = 0; i < points.size() && s.points.size() < o_.max_scan_points; ++i) {
    const float d2 = points[i].squaredNorm();
    if (!(d2 >= b2 && d2 <= r2) || !std::isfinite(offsets[i])) continue;
    s.points.push_back(points[i]);
    s.offsets.push_back(offsets[i]);
  }
  process();
  refresh_output();
}

void LioFilter::advance_to(double t, ScanMotion* motion) {
  while (imu_head_ < imu_.size() && imu_[imu_head_].t <= t) {
    const ImuSample& s = imu_[imu_head_++];
    propagate(x_, P_, held_.gyro, held_.accel, s.t - t_, o_.noise);
    t_ = s.t;
    held_ = s;
    if (motion) motion->push(t_, x_, held_.gyro, held_.accel);
  }
  if (t > t_) {
    propagate(x_, P_, held_.gyro, held_.accel, t - t_, o_.noise);
    t_ = t;
  }
  if (imu_head_ > 0 && imu_head_ * 2 >= imu_.size()) {  // compact, keeping capacity
    imu_.erase(imu_.begin(), imu_.begin() + static_cast<std::ptrdiff_t>(imu_head_));
    imu_head_ = 0;
  }
  ++version_;
}

void LioFilter::process() {
  while (scan_count_ > 0) {
    PendingScan& s = scans_[scan_head_];
    const bool late = s.t_end <= t_;
    if (!late && t_latest_ < s.t_end) break;  // wait for the IMU to cover it
    if (late) {
      ++health_.scans_dropped;
    } else {
      motion_.clear();
      motion_.push(t_, x_, held_.gyro, held_.accel);
      advance_to(s.t_end, &motion_);
      process_scan(s);
    }
    scan_head_ = (scan_head_ + 1) % scans_.size();
    --scan_count_;
  }
  // No scan covers the buffered IMU yet: move the filter on through what is
  // older than max_scan_wait (never past a pending scan's start).
  double limit = t_latest_ - o_.max_scan_wait;
  if (scan_count_ > 0) limit = std::min(limit, scans_[scan_head_].t_start);
  if (imu_head_ < imu_.size() && imu_[imu_head_].t <= limit) advance_to(limit, nullptr);
}

void LioFilter::process_scan(PendingScan& s) {
  ++health_.scans;
  health_.scan_points = static_cast<int>(s.points.size());
  undistort(s.points, s.offsets, s.t_start, s.t_end, motion_, x_.R_IL, x_.t_IL, undistorted_);
  filter_.filter(undistorted_, downsampled_);
  health_.downsampled_points = static_cast<int>(downsampled_.size());
  bool add = false;
  if (map_.voxels() == 0) {
    // The first scan builds the map at the initial pose.
    health_.last = UpdateSummary{};
    health_.last.applied = health_.last.converged = !downsampled_.empty();
    health_.last.matched = static_cast<int>(downsampled_.size());
    add = health_.last.applied;
  } else {
    health_.last = iekf_update(x_, P_, downsampled_, map_, o_.match);
    add = health_.last.applied;
    if (!health_.last.applied) ++health_.scans_rejected;
    if (health_.last.degenerate) ++health_.degenerate_scans;
  }
  if (add) {
    health_.last_update_time = t_;
    health_.gap_since_update = false;
  }
  if (add && s.t_end < settle_until_ && map_.voxels() > 0) {
    ++health_.scans_not_mapped;
    add = false;
  }
  if (add) {
    const Eigen::Matrix3d RR = x_.R * x_.R_IL;
    const Eigen::Vector3d tt = x_.R * x_.t_IL + x_.p;
    world_.resize(downsampled_.size());
    for (std::size_t i = 0; i < downsampled_.size(); ++i)
      world_[i] = (RR * downsampled_[i].cast<double>() + tt).cast<float>();
    map_.add(world_);
  }
  ++version_;
  scan_done_ = true;
}

void LioFilter::refresh_output() {
  if (!initialized_) return;
  if (pred_version_ != version_) {  // the filter moved: replay the buffer
    pred_ = x_;
    t_pred_ = t_;
    ImuSample h = held_;
    for (std::size_t i = imu_head_; i < imu_.size(); ++i) {
      pred_ = propagate_mean(pred_, h.gyro, h.accel, imu_[i].t - t_pred_);
      t_pred_ = imu_[i].t;
      h = imu_[i];
    }
    pred_version_ = version_;
  } else if (imu_.size() > imu_head_ && imu_.back().t > t_pred_) {
    const ImuSample& h = imu_.size() - imu_head_ >= 2 ? imu_[imu_.size() - 2] : held_;
    pred_ = propagate_mean(pred_, h.gyro, h.accel, imu_.back().t - t_pred_);
    t_pred_ = imu_.back().t;
  }
  world_R_map_.setIdentity();
  if (o_.align_gravity)
    world_R_map_ =
        Eigen::Quaterniond::FromTwoVectors(x_.g, Eigen::Vector3d(0, 0, -1)).toRotationMatrix();
  out_ = pred_;
  out_.R = world_R_map_ * pred_.R;
  out_.p = o_.initial_position + world_R_map_ * (pred_.p - o_.initial_position);
  out_.v = world_R_map_ * pred_.v;
  out_.g = world_R_map_ * pred_.g;
}

void LioFilter::map_in_world(std::vector<Eigen::Vector3f>& out) const {
  out.clear();
  map_.collect(out);
  // The output's transform (refresh_output): about the initial position.
  const Eigen::Matrix3f R = world_R_map_.cast<float>();
  const Eigen::Vector3f p0 = o_.initial_position.cast<float>();
  for (auto& q : out) q = p0 + R * (q - p0);
}

bool LioFilter::unreliable() const {
  if (!initialized_) return true;
  if (health_.gap_since_update) return true;
  if (t_latest_ < settle_until_) return true;  // still settling after a gap
  if (health_.last_update_time < 0 || t_latest_ - health_.last_update_time > o_.scan_timeout)
    return true;
  return !health_.last.applied || health_.last.matched < o_.match.min_matched_points;
}

}  // namespace amflow::lio
