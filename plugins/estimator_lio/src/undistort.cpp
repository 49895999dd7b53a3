#include "amflow/lio/undistort.hpp"

#include <algorithm>

#include "amflow/math/rotation.hpp"

namespace amflow::lio {

void ScanMotion::push(double t, const State& x, const Eigen::Vector3d& gyro,
                      const Eigen::Vector3d& accel) {
  MotionSegment s;
  s.t = t;
  s.R = x.R;
  s.p = x.p;
  s.v = x.v;
  s.a = x.R * (accel - x.ba) + x.g;
  s.omega = gyro - x.bg;
  seg_.push_back(s);
}

void ScanMotion::pose_at(double t, Eigen::Matrix3d* R, Eigen::Vector3d* p) const {
  auto it = std::upper_bound(seg_.begin(), seg_.end(), t,
                             [](double v, const MotionSegment& s) { return v < s.t; });
  const MotionSegment& s = (it == seg_.begin()) ? seg_.front() : *(it - 1);
  const double tau = t - s.t;
  *R = s.R * math::so3_exp(s.omega * tau);
  *p = s.p + s.v * tau + 0.5 * s.a * tau * tau;
}

void undistort(const std::vector<Eigen::Vector3f>& in, const std::vector<float>& offsets,
               double t_scan, double t_end, const ScanMotion& motion, const Eigen::Matrix3d& R_IL,
               const Eigen::Vector3d& t_IL, std::vector<Eigen::Vector3f>& out) {
  out.resize(in.size());
  if (motion.empty()) {
    std::copy(in.begin(), in.end(), out.begin());
    return;
  }
  Eigen::Matrix3d R_end;
  Eigen::Vector3d p_end;
  motion.pose_at(t_end, &R_end, &p_end);
  const Eigen::Matrix3d R_endT = R_end.transpose();
  // Points of one scan come in time order in practice: reuse the pose of the
  // previous point within 20 us (at 2 m/s and 2 rad/s: 0.04 mm, 0.4 mm at
  // 10 m), a quarter of the pose evaluations of a 200 kpts/s sensor.
  double t_prev = -1e300;
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();  // maps p_L(t_i) to p_L(t_end)
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double t = t_scan + static_cast<double>(offsets[i]);
    if (std::abs(t - t_prev) > 2e-5) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      motion.pose_at(t, &R, &p);
      // p_I_end = R_end^T (R (R_IL x + t_IL) + p - p_end); p_L_end = R_IL^T (p_I_end - t_IL).
      const Eigen::Matrix3d Rrel = R_endT * R;
      A = R_IL.transpose() * Rrel * R_IL;
      b = R_IL.transpose() * (Rrel * t_IL + R_endT * (p - p_end) - t_IL);
      t_prev = t;
    }
    out[i] = (A * in[i].cast<double>() + b).cast<float>();
  }
}

}  // namespace amflow::lio
