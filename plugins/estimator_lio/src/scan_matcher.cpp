#include "amflow/lio/scan_matcher.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "amflow/lio/plane_fit.hpp"
#include "amflow/math/rotation.hpp"

namespace amflow::lio {

double residual_weight(const Plane& plane, const MatchOptions& o) {
  const double s2 = o.point_noise * o.point_noise;
  return s2 / (s2 + o.plane_fit_noise * plane.mean_sq_distance);
}

int PointToPlane::linearize(const State& x, const std::vector<Eigen::Vector3f>& pts,
                            const VoxelMap& map, const MatchOptions& o, int cols,
                            Eigen::Matrix<double, 12, 12>& HtH, Eigen::Matrix<double, 12, 1>& Htr,
                            double* sum_r2, Eigen::Matrix<double, 6, 6>* pose_info) const {
  HtH.setZero();
  Htr.setZero();
  double r2 = 0.0, range2 = 0.0;
  int matched = 0;
  Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix3d RR = x.R * x.R_IL;
  const Eigen::Vector3d tt = x.R * x.t_IL + x.p;
  const float max_d = static_cast<float>(o.max_neighbour_distance);
  Neighbours nb;
  Eigen::Matrix<double, 12, 1> h = Eigen::Matrix<double, 12, 1>::Zero();
  for (const Eigen::Vector3f& pl : pts) {
    const Eigen::Vector3d p_L = pl.cast<double>();
    const Eigen::Vector3d p_W = RR * p_L + tt;
    map.nearest(p_W.cast<float>(), o.num_neighbours, max_d, nb);
    if (nb.count < o.num_neighbours) continue;
    const Plane plane = fit_plane(nb.points.data(), nb.count, o.plane_threshold);
    if (!plane.valid) continue;
    const double r = plane.distance(p_W);
    if (std::abs(r) > o.max_residual) continue;
    const double wi = residual_weight(plane, o);
    const Eigen::Vector3d p_I = x.R_IL * p_L + x.t_IL;
    const Eigen::Vector3d nb_I = x.R.transpose() * plane.n;  // normal in the IMU frame
    h.segment<3>(idx::kRot) = p_I.cross(nb_I);
    h.segment<3>(idx::kPos) = plane.n;
    if (cols > 6) {
      h.segment<3>(idx::kExtRot) = p_L.cross(x.R_IL.transpose() * nb_I);
      h.segment<3>(idx::kExtPos) = nb_I;
    }
    HtH.topLeftCorner(cols, cols).noalias() += wi * h.head(cols) * h.head(cols).transpose();
    Htr.head(cols) += wi * h.head(cols) * r;
    info.noalias() += h.head<6>() * h.head<6>().transpose();
    r2 += r * r;
    range2 += p_I.squaredNorm();
    ++matched;
  }
  if (sum_r2) *sum_r2 = r2;
  if (pose_info) {
    // Rotation columns / rho: a rotation moves a point at range rho by rho dtheta.
    const double rho = matched > 0 ? std::sqrt(range2 / matched) : 1.0;
    Eigen::Matrix<double, 6, 1> s;
    s << Eigen::Vector3d::Constant(1.0 / std::max(rho, 1e-3)), Eigen::Vector3d::Ones();
    *pose_info = s.asDiagonal() * info * s.asDiagonal();
  }
  return matched;
}

UpdateSummary iekf_update(State& x, Covariance& P, const std::vector<Eigen::Vector3f>& pts,
                          const VoxelMap& map, const MatchOptions& o) {
  UpdateSummary sum;
  const int k = o.estimate_extrinsic ? 12 : 6;
  const State prior = x;
  const Covariance P0 = P;
  const double w = 1.0 / (o.point_noise * o.point_noise);
  PointToPlane model;
  Eigen::Matrix<double, 12, 12> HtH;
  Eigen::Matrix<double, 12, 1> Htr;
  Eigen::Matrix<double, 6, 6> info;
  Eigen::Matrix<double, kDim, 12> KH = Eigen::Matrix<double, kDim, 12>::Zero();
  State xj = x;
  for (int it = 0; it < o.max_iterations; ++it) {
    double r2 = 0.0;
    sum.matched = model.linearize(xj, pts, map, o, k, HtH, Htr, &r2, &info);
    sum.iterations = it + 1;
    if (sum.matched < o.min_matched_points) break;
    sum.rms_residual = std::sqrt(r2 / sum.matched);
    // K = P H^T (H P H^T + R)^-1 with H = [A 0] and R = I / w, by the
    // push-through identity: K = P_{:,k} (w A^T A P_kk + I)^-1 w A^T — no
    // m x m inverse and no P^-1 (the fixed-extrinsic block may be singular).
    const Eigen::Matrix<double, 12, 12> WHtH = w * HtH;
    Eigen::Matrix<double, 12, 12> S = Eigen::Matrix<double, 12, 12>::Identity();
    S.topLeftCorner(k, k) += WHtH.topLeftCorner(k, k) * P0.topLeftCorner(k, k);
    Eigen::Matrix<double, 12, 12> M = Eigen::Matrix<double, 12, 12>::Identity();
    M.topLeftCorner(k, k) = S.topLeftCorner(k, k).partialPivLu().inverse();
    const Eigen::Matrix<double, kDim, 12> PM = P0.leftCols<12>() * M;  // columns >= k unused
    KH.leftCols(k) = PM.leftCols(k) * WHtH.topLeftCorner(k, k);
    const Eigen::Matrix<double, kDim, 1> Kr = PM.leftCols(k) * (w * Htr.head(k));
    const ErrorVector dxj = xj.minus(prior);
    const ErrorVector dx = -Kr - dxj + KH.leftCols(k) * dxj.head(k);
    // dx, like dxj, lives in the prior's tangent space: apply the sum there
    // (xj [+] dx would read the gravity part in xj's tangent basis).
    xj = prior.plus(dxj + dx);
    sum.applied = true;
    if (dx.cwiseAbs().maxCoeff() < o.convergence) {
      sum.converged = true;
      break;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(info, Eigen::EigenvaluesOnly);
  sum.eigenvalues = es.eigenvalues();
  sum.min_eigenvalue = sum.eigenvalues(0);
  sum.degenerate =
      sum.matched < o.min_matched_points || sum.min_eigenvalue < o.degeneracy_threshold;
  if (!sum.applied || !xj.finite()) {
    sum.applied = false;
    return sum;  // x, P keep the prior: the caller flags the scan
  }
  x = xj;
  P = P0 - KH.leftCols(k) * P0.topRows(k);
  // P is written in the prior's tangent space; carry the gravity rows to the
  // tangent plane at the new g (the rotation that moved g, in the new basis).
  const Eigen::Vector2d dg = xj.minus(prior).segment<2>(idx::kGrav);
  if (dg.squaredNorm() > 0.0) {
    const Eigen::Matrix2d T =
        s2_basis(xj.g).transpose() * math::so3_exp(s2_basis(prior.g) * dg) * s2_basis(prior.g);
    Covariance Tf = Covariance::Identity();
    Tf.block<2, 2>(idx::kGrav, idx::kGrav) = T;
    P = Tf * P * Tf.transpose();
  }
  P = 0.5 * (P + P.transpose());
  return sum;
}

}  // namespace amflow::lio
