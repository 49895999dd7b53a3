#include "amflow/lio/plane_fit.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace amflow::lio {

Plane fit_plane(const Eigen::Vector3f* points, int count, double max_point_distance) {
  Plane pl;
  if (count < 3) return pl;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < count; ++i) c += points[i].cast<double>();
  c /= count;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d e = points[i].cast<double>() - c;
    C.noalias() += e * e.transpose();
  }
  C /= count;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(C);  // eigenvalues ascending
  if (es.eigenvalues()(1) < 1e-6) return pl;
  pl.n = es.eigenvectors().col(0).normalized();
  pl.d = -pl.n.dot(c);
  pl.mean_sq_distance = std::max(es.eigenvalues()(0), 0.0);
  for (int i = 0; i < count; ++i)
    pl.max_distance = std::max(pl.max_distance, std::abs(pl.distance(points[i].cast<double>())));
  pl.valid = pl.n.allFinite() && pl.max_distance <= max_point_distance;
  return pl;
}

}  // namespace amflow::lio
