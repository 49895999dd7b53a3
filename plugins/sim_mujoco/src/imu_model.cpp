#include "amflow/sim/imu_model.hpp"

#include <cmath>

namespace amflow::sim {

ImuModel::ImuModel(const ImuNoiseParams& p, std::uint64_t seed) : p_(p), rng_(seed) {
  for (int i = 0; i < 3; ++i) bg_(i) = rng_.normal(0.0, p_.gyro_turn_on_bias);
  for (int i = 0; i < 3; ++i) ba_(i) = rng_.normal(0.0, p_.accel_turn_on_bias);
}

double ImuModel::gyro_sample_std() const { return p_.gyro_noise_density * std::sqrt(p_.rate); }
double ImuModel::accel_sample_std() const { return p_.accel_noise_density * std::sqrt(p_.rate); }

msgs::Imu ImuModel::sample(Time stamp, const Eigen::Vector3d& omega,
                           const Eigen::Vector3d& specific_force) {
  msgs::Imu m;
  m.stamp = stamp;
  const double sg = gyro_sample_std(), sa = accel_sample_std();
  for (int i = 0; i < 3; ++i) {
    m.angular_velocity(i) = omega(i) + bg_(i) + rng_.normal(0.0, sg);
    m.linear_acceleration(i) = specific_force(i) + ba_(i) + rng_.normal(0.0, sa);
  }
  const double sqdt = std::sqrt(1.0 / p_.rate);
  for (int i = 0; i < 3; ++i) bg_(i) += p_.gyro_bias_random_walk * sqdt * rng_.normal();
  for (int i = 0; i < 3; ++i) ba_(i) += p_.accel_bias_random_walk * sqdt * rng_.normal();
  return m;
}

}  // namespace amflow::sim
