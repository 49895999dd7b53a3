// Sensor noise statistics against the parameters they were built from.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "amflow/sim/imu_model.hpp"
#include "amflow/sim/mocap.hpp"
#include "amflow/sim/wind.hpp"

using namespace amflow;
using namespace amflow::sim;

namespace {
struct Stats {
  double mean = 0, std = 0;
};
Stats stats(const std::vector<double>& x) {
  Stats s;
  for (double v : x) s.mean += v;
  s.mean /= static_cast<double>(x.size());
  for (double v : x) s.std += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(s.std / static_cast<double>(x.size() - 1));
  return s;
}
}  // namespace

TEST(SimImuNoise, WhiteNoiseHasTheDatasheetDensity) {
  ImuNoiseParams p;
  p.gyro_bias_random_walk = p.accel_bias_random_walk = 0;
  p.gyro_turn_on_bias = p.accel_turn_on_bias = 0;
  ImuModel imu(p, 11);
  const Eigen::Vector3d w(0.1, -0.2, 0.3), f(0.0, 0.0, 9.81);
  const int n = 20000;
  std::vector<double> gx(n), az(n);
  for (int k = 0; k < n; ++k) {
    const auto s = imu.sample(Time::from_seconds(k / p.rate), w, f);
    gx[static_cast<std::size_t>(k)] = s.angular_velocity.x();
    az[static_cast<std::size_t>(k)] = s.linear_acceleration.z();
  }
  // sigma_d = N sqrt(rate): BMI088 0.014 deg/s/rtHz at 200 Hz = 3.46e-3 rad/s.
  const double sg = 0.014 * M_PI / 180 * std::sqrt(200.0);
  const double sa = 175e-6 * 9.80665 * std::sqrt(200.0);
  const Stats g = stats(gx), a = stats(az);
  EXPECT_NEAR(g.std, sg, 0.03 * sg);
  EXPECT_NEAR(a.std, sa, 0.03 * sa);
  EXPECT_NEAR(g.mean, 0.1, 4 * sg / std::sqrt(n));
  EXPECT_NEAR(a.mean, 9.81, 4 * sa / std::sqrt(n));
}

TEST(SimImuNoise, BiasRandomWalkVarianceGrowsLinearly) {
  // Var(b(T) - b(0)) = sigma_b^2 T over independent runs.
  ImuNoiseParams p;
  p.gyro_noise_density = p.accel_noise_density = 0;
  p.gyro_turn_on_bias = p.accel_turn_on_bias = 0;
  const int runs = 400, k1 = 200, k2 = 400;  // 1 s and 2 s at 200 Hz
  std::vector<double> b1, b2, a2;
  for (int r = 0; r < runs; ++r) {
    ImuModel imu(p, 1000 + static_cast<std::uint64_t>(r));
    for (int k = 0; k < k2; ++k) {
      imu.sample(Time{}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      if (k + 1 == k1)
        for (int i = 0; i < 3; ++i) b1.push_back(imu.gyro_bias()(i));
    }
    for (int i = 0; i < 3; ++i) b2.push_back(imu.gyro_bias()(i));
    for (int i = 0; i < 3; ++i) a2.push_back(imu.accel_bias()(i));
  }
  const double v1 = std::pow(stats(b1).std, 2), v2 = std::pow(stats(b2).std, 2);
  const double va = std::pow(stats(a2).std, 2);
  // 1200 samples: the variance estimate has ~4% relative spread; allow 15%.
  EXPECT_NEAR(v1, p.gyro_bias_random_walk * p.gyro_bias_random_walk * 1.0, 0.15 * v1);
  EXPECT_NEAR(v2, p.gyro_bias_random_walk * p.gyro_bias_random_walk * 2.0, 0.15 * v2);
  EXPECT_NEAR(va, p.accel_bias_random_walk * p.accel_bias_random_walk * 2.0, 0.15 * va);
  EXPECT_NEAR(v2 / v1, 2.0, 0.3);
}

TEST(SimImuNoise, TurnOnBiasSpreadMatchesItsParameter) {
  ImuNoiseParams p;
  std::vector<double> bg, ba;
  for (int r = 0; r < 1000; ++r) {
    ImuModel imu(p, 5000 + static_cast<std::uint64_t>(r));
    bg.push_back(imu.gyro_bias().y());
    ba.push_back(imu.accel_bias().x());
  }
  EXPECT_NEAR(stats(bg).std, p.gyro_turn_on_bias, 0.08 * p.gyro_turn_on_bias);
  EXPECT_NEAR(stats(ba).std, p.accel_turn_on_bias, 0.08 * p.accel_turn_on_bias);
}

TEST(SimMocapNoise, NoiseStdAndLatencyMatchParameters) {
  MocapParams p;
  MocapModel mc(p, 3);
  const Eigen::Vector3d pos(1, 2, 3);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  std::vector<double> ex, eth;
  int delivered = 0;
  for (int k = 0; k < 5000; ++k) {  // 1 ms ticks, capture at 100 Hz
    const Time t = Time::from_seconds(k * 1e-3);
    if (k % 10 == 0) mc.capture(t, pos, q);
    if (auto m = mc.deliver(t)) {
      ++delivered;
      EXPECT_GE((t - m->stamp).seconds(), p.latency - 1e-9);
      EXPECT_LE((t - m->stamp).seconds(), p.latency + 1e-3 + 1e-9);
      ex.push_back(m->position.x() - pos.x());
      eth.push_back((m->orientation * q.conjugate()).vec().z() * 2.0);  // small angle about z
    }
  }
  EXPECT_EQ(delivered, 499);
  EXPECT_NEAR(stats(ex).std, p.position_std, 0.1 * p.position_std);
  EXPECT_NEAR(stats(eth).std, p.orientation_std, 0.1 * p.orientation_std);
}

TEST(SimEncoderNoise, ReadingsAreQuantisedToTwelveBits) {
  EncoderParams p;
  EncoderModel enc(p, 9);
  msgs::JointState js;
  const double res = 2 * M_PI / 4096;
  for (int k = 0; k < 1000; ++k) {
    const double q[2] = {0.001 * k, -0.37 + 1e-4 * k}, qd[2] = {0.5, -0.5};
    enc.sample(Time{}, q, qd, 2, js);
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(std::abs(js.position[static_cast<std::size_t>(i)] - q[i]), 0.5 * res + 1e-12);
      const double counts = js.position[static_cast<std::size_t>(i)] / res;
      EXPECT_NEAR(counts, std::round(counts), 1e-6);
    }
  }
}

TEST(SimWind, GustsHaveTheDrydenIntensityAndCorrelationLength) {
  WindParams p;
  p.enabled = true;
  Wind w(p, 21);
  // MIL-F-8785C at the 10 ft floor: sigma_w = 0.1 W20, sigma_u = sigma_w / (0.177 + 0.00823)^0.4.
  const double sw = 0.1 * p.w20, su = sw / std::pow(0.177 + 0.000823 * 10.0, 0.4);
  EXPECT_NEAR(w.sigma().z(), sw, 1e-12);
  EXPECT_NEAR(w.sigma().x(), su, 1e-12);
  const double dt = 0.01;
  const int n = 1000000;  // ~1300 correlation times: ~3% error on the std
  const int lag = static_cast<int>(std::round(w.length_scale().x() / p.steady.norm() / dt));
  std::vector<double> u(n), vz(n);
  for (int k = 0; k < n; ++k) {
    w.step(dt);
    u[static_cast<std::size_t>(k)] = w.velocity().x() - p.steady.x();
    vz[static_cast<std::size_t>(k)] = w.velocity().z();
  }
  const Stats su_s = stats(u), sz_s = stats(vz);
  EXPECT_NEAR(su_s.std, su, 0.1 * su);
  EXPECT_NEAR(sz_s.std, sw, 0.1 * sw);
  EXPECT_NEAR(su_s.mean, 0.0, 0.2 * su);
  // First-order Gauss-Markov: autocorrelation e^-1 at one length scale of travel.
  double c = 0;
  for (int k = 0; k + lag < n; ++k)
    c += u[static_cast<std::size_t>(k)] * u[static_cast<std::size_t>(k + lag)];
  c /= (n - lag) * su_s.std * su_s.std;
  EXPECT_NEAR(c, std::exp(-1.0), 0.1);
}
