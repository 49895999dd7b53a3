// The whole filter on a synthetic flight with exact geometry and a noisy,
// biased IMU: static initialisation, propagation, undistortion, IEKF and
// map growth together track the truth; an IMU gap is flagged and survived.
#include <gtest/gtest.h>

#include <cstdio>

#include "amflow/lio/lio_filter.hpp"
#include "amflow/math/rotation.hpp"
#include "synthetic_scene.hpp"

using namespace amflow::lio;
using amflow::math::so3_exp;
using amflow::math::so3_log;

namespace {
// Truth: at rest for 1 s, then a smooth figure with a yaw swing.
struct Truth {
  Eigen::Vector3d p0{0.5, 0.5, 1.5};
  double yaw_amp = 0.6;  // rad
  double spin = 0.0;     // rad/s of steady yaw on top of the swing
  double s(double t) const { return t < 1.0 ? 0.0 : t - 1.0; }
  Eigen::Vector3d p(double t) const {
    const double u = s(t), e = 1.0 - std::exp(-u);  // eases in from rest
    return p0 + e * Eigen::Vector3d(2.0 * std::sin(0.5 * u), 1.5 * std::sin(0.3 * u),
                                    0.3 * std::sin(0.7 * u));
  }
  double yaw(double t) const {
    const double u = s(t);
    return (1.0 - std::exp(-u)) * (yaw_amp * std::sin(0.4 * u) + spin * u);
  }
  Eigen::Matrix3d R(double t) const { return amflow::math::euler_zyx_to_rotation({0, 0, yaw(t)}); }
};

struct FlightResult {
  double max_p = 0, max_att = 0, final_p = 0;
  double tilt_after_init = 0, final_tilt = 0;  // rad: angle between true and estimated body z
  Eigen::Vector3d final_ba = Eigen::Vector3d::Zero();
  std::uint64_t gaps = 0, spikes = 0, held = 0, not_mapped = 0;
  bool unreliable_in_gap = false, reliable_at_end = false;
};

struct FlightSetup {
  double spin = 0.0;  // Truth::spin
  Eigen::Vector3d ba{0.03, -0.02, 0.04};
  double init_accel_bias_std = LioOptions{}.init_accel_bias_std;
  double spike_rate = 0.0;  // fraction of samples with a +-20 spike on one axis
  double gap = 0.1;         // s without IMU from 3 s (with_gap)
  double gap_rate_std = LioOptions{}.gap_rate_std;
  double gap_settle_time = LioOptions{}.gap_settle_time;
  bool imu_gate = true;
};

FlightResult fly(double duration, bool with_gap, const FlightSetup& setup = {}) {
  Truth tr;
  tr.spin = setup.spin;
  const test::Scene scene;
  LioOptions o;
  o.init_accel_bias_std = setup.init_accel_bias_std;
  o.initial_position = tr.p0;
  o.R_IL = amflow::math::euler_zyx_to_rotation({M_PI, 0, 0});
  o.t_IL = {0, 0, -0.12};
  o.scan_leaf = 0.4;
  o.imu_gate.enabled = setup.imu_gate;
  o.gap_rate_std = setup.gap_rate_std;
  o.gap_accel_std = setup.gap_rate_std > 0 ? LioOptions{}.gap_accel_std : 0.0;
  o.gap_settle_time = setup.gap_settle_time;
  LioFilter f(o);
  std::mt19937 spike_rng(23);
  std::uniform_real_distribution<double> u01(0, 1);
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d bg(0.002, -0.001, 0.0015), ba = setup.ba;
  const double h = 1e-4;  // numerical derivatives of the analytic truth
  FlightResult run;
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> off;
  const int scans = static_cast<int>(duration * 10);
  for (int k = 0; k < static_cast<int>(duration * 200); ++k) {
    const double t = k * 0.005;
    if (with_gap && t > 3.0 && t < 3.0 + setup.gap) continue;  // no IMU
    const Eigen::Matrix3d R = tr.R(t);
    const Eigen::Vector3d a = (tr.p(t + h) - 2 * tr.p(t) + tr.p(t - h)) / (h * h);
    const Eigen::Vector3d w = so3_log(tr.R(t).transpose() * tr.R(t + h)) / h;
    ImuSample s;
    s.t = t;
    s.gyro = w + bg + 2.5e-4 * std::sqrt(200.0) * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.accel = R.transpose() * (a + Eigen::Vector3d(0, 0, 9.81)) + ba +
              1.7e-3 * std::sqrt(200.0) * Eigen::Vector3d(n(rng), n(rng), n(rng));
    if (t > 1.5 && u01(spike_rng) < setup.spike_rate) {
      const int axis = static_cast<int>(u01(spike_rng) * 6) % 6;
      const double d = u01(spike_rng) < 0.5 ? -20.0 : 20.0;
      (axis < 3 ? s.gyro : s.accel)(axis % 3) += d;
      ++run.spikes;
    }
    f.add_imu(s);
    if (with_gap && t > 3.0 + setup.gap && t < 3.1 + setup.gap)
      run.unreliable_in_gap |= f.unreliable();
    // A scan ends every 0.1 s; the next IMU sample makes it processable.
    if (k % 20 == 19 && k / 20 < scans) {
      const double t0 = (k / 20) * 0.1;
      pts.clear();
      off.clear();
      for (int i = 0; i < 4000; ++i) {
        const double ti = t0 + 0.1 * i / 4000.0;
        const Eigen::Matrix3d Rw = tr.R(ti) * o.R_IL;
        const Eigen::Vector3d org = tr.R(ti) * o.t_IL + tr.p(ti);
        const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), -std::abs(n(rng))).normalized();
        const double r = scene.ray(org, Rw * d);
        if (r > 40) continue;
        pts.push_back((d * (r + 0.01 * n(rng))).cast<float>());
        off.push_back(static_cast<float>(ti - t0));
      }
      f.add_scan(t0, 0.1 * 3999 / 4000.0, pts, off);
    }
    if (f.initialized() && t > 1.5) {
      const double e = (f.output().p - tr.p(t)).norm();
      run.max_p = std::max(run.max_p, e);
      run.final_p = e;
      run.max_att = std::max(run.max_att, so3_log(R.transpose() * f.output().R).norm());
    }
    if (f.initialized()) {
      const double tilt = std::acos(std::min(1.0, R.col(2).dot(f.output().R.col(2))));
      if (run.tilt_after_init == 0.0) run.tilt_after_init = tilt;
      run.final_tilt = tilt;
      run.final_ba = f.state().ba;
    }
  }
  run.gaps = f.health().imu_gaps;
  run.held = f.health().imu_shocks;
  run.not_mapped = f.health().scans_not_mapped;
  run.reliable_at_end = !f.unreliable();
  return run;
}
}  // namespace

TEST(LioFilter, TracksASyntheticFlightWithANoisyBiasedImu) {
  const FlightResult r = fly(12.0, false);
  EXPECT_LT(r.max_p, 0.03);
  EXPECT_LT(r.max_att * 180 / M_PI, 0.3);
  EXPECT_TRUE(r.reliable_at_end);
  EXPECT_EQ(r.gaps, 0u);
}

TEST(LioFilter, YawMotionSeparatesTheAccelerometerBiasFromTheTilt) {
  // A horizontal accelerometer bias of 6.4 mg reads as a 0.37 deg tilt at
  // rest; two turns of yaw make it observable, and a consistent filter (its
  // prior set to the bias's size) must then find both the bias and the
  // true vertical.
  FlightSetup setup;
  setup.spin = 1.0;
  setup.ba = {0.05, -0.04, 0.02};
  setup.init_accel_bias_std = 0.05;
  const FlightResult r = fly(14.0, false, setup);
  const double deg = 180 / M_PI;
  EXPECT_GT(r.tilt_after_init * deg, 0.3);  // what the static alignment can know
  EXPECT_LT(r.final_tilt * deg, 0.05);
  EXPECT_LT((r.final_ba.head<2>() - setup.ba.head<2>()).norm(), 0.01);
  EXPECT_LT(r.max_p, 0.05);
}

TEST(LioFilter, FlagsAnImuGapAndRecovers) {
  const FlightResult r = fly(6.0, true);
  EXPECT_EQ(r.gaps, 1u);
  EXPECT_TRUE(r.unreliable_in_gap);
  EXPECT_TRUE(r.reliable_at_end);
  EXPECT_LT(r.final_p, 0.05);
}

TEST(LioFilter, RejectsInvalidOptionsByName) {
  LioOptions o;
  o.scan_leaf = 0;
  try {
    LioFilter f(o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scan_leaf"), std::string::npos) << e.what();
  }
  o = LioOptions{};
  o.match.plane_fit_noise = -1.0;
  try {
    LioFilter f(o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("plane_fit_noise"), std::string::npos) << e.what();
  }
}

// IMU shocks (2% of the samples with a 20-unit spike on one axis, the fault
// campaign's imu_spikes): the gate holds each of them, and the track stays
// as good as the clean flight's; without the gate the same spikes tilt the
// estimate by degrees (a 20 rad/s spike over 5 ms is 0.1 rad).
TEST(LioFilter, HoldsImuShocksAndTracksAsWithoutThem) {
  FlightSetup spiky;
  spiky.spike_rate = 0.02;
  const FlightResult r = fly(12.0, false, spiky);
  EXPECT_GT(r.spikes, 25u);
  EXPECT_EQ(r.held, r.spikes);
  EXPECT_LT(r.max_p, 0.03);
  EXPECT_LT(r.max_att * 180 / M_PI, 0.3);
  EXPECT_TRUE(r.reliable_at_end);
  spiky.imu_gate = false;
  const FlightResult u = fly(12.0, false, spiky);
  EXPECT_EQ(u.held, 0u);
  EXPECT_GT(u.max_att * 180 / M_PI, 1.0);
}

TEST(ImuGate, HoldsAShockBelievesAJumpThatLastsAndResetsAfterAGap) {
  ImuGate g;  // 3 rad/s, 15 m/s^2, 3 held samples, 0.05 s gap
  auto sample = [](double t, double w, double a) {
    ImuSample s;
    s.t = t;
    s.gyro = Eigen::Vector3d(w, 0, 0);
    s.accel = Eigen::Vector3d(0, 0, a);
    return s;
  };
  EXPECT_EQ(g.filter(sample(0.000, 0.1, 9.8)).gyro.x(), 0.1);
  // One gyro spike: held (the last accepted values, the new stamp).
  const ImuSample h = g.filter(sample(0.005, 20.1, 9.8));
  EXPECT_EQ(h.gyro.x(), 0.1);
  EXPECT_EQ(h.t, 0.005);
  EXPECT_EQ(g.filter(sample(0.010, 0.12, 9.8)).gyro.x(), 0.12);
  // An accelerometer spike just over the limit: held; just under: passed.
  EXPECT_EQ(g.filter(sample(0.015, 0.12, 9.8 + 15.01)).accel.z(), 9.8);
  EXPECT_EQ(g.filter(sample(0.020, 0.12, 9.8 + 14.99)).accel.z(), 9.8 + 14.99);
  EXPECT_EQ(g.rejected(), 2u);
  // A step that lasts: three samples held, the fourth believed, then tracked.
  g.filter(sample(0.025, 0.12, 9.8));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(g.filter(sample(0.030 + 0.005 * i, 5.0, 9.8)).gyro.x(), 0.12);
  EXPECT_EQ(g.filter(sample(0.045, 5.0, 9.8)).gyro.x(), 5.0);
  EXPECT_EQ(g.filter(sample(0.050, 5.1, 9.8)).gyro.x(), 5.1);
  EXPECT_EQ(g.believed_jumps(), 1u);
  // After a gap longer than reset_gap the first sample is taken as it is.
  EXPECT_EQ(g.filter(sample(0.200, -4.0, 9.8)).gyro.x(), -4.0);
  EXPECT_EQ(g.rejected(), 5u);
  // Disabled: everything passes.
  ImuGateOptions off;
  off.enabled = false;
  ImuGate pass(off);
  pass.filter(sample(0.0, 0.0, 9.8));
  EXPECT_EQ(pass.filter(sample(0.005, 50.0, 9.8)).gyro.x(), 50.0);
  EXPECT_THROW(ImuGate(ImuGateOptions{.max_held = 0}), std::invalid_argument);
}

// A 0.4 s IMU gap during a fast yaw spin (2 rad/s on top of the swing): the
// held sample is a poor guess of the motion across it. The covariance grown
// for the gap lets the next scans correct the state, and the scans that
// settle it stay out of the map; the track is back within centimetres. In
// this rich synthetic scene the same gap with neither (FAST-LIO2's
// behaviour) recovers too, with a larger peak error; in the sparse outdoor
// field it did not (fault campaign, imu_faults, seed 111: a scan mapped at
// the post-gap pose held the state 2 degrees and 0.5 m/s off for good).
TEST(LioFilter, RecoversFromALongImuGapInAFastTurn) {
  FlightSetup s;
  s.spin = 2.0;
  s.gap = 0.4;
  const FlightResult r = fly(10.0, true, s);
  EXPECT_EQ(r.gaps, 1u);
  EXPECT_TRUE(r.unreliable_in_gap);
  EXPECT_GE(r.not_mapped, 3u);
  EXPECT_TRUE(r.reliable_at_end);
  EXPECT_LT(r.final_p, 0.05);
  s.gap_rate_std = 0.0;
  s.gap_settle_time = 0.0;
  const FlightResult plain = fly(10.0, true, s);
  EXPECT_EQ(plain.not_mapped, 0u);
  std::printf("0.4 s IMU gap in a 2 rad/s turn: final position error %.4f m (plain: %.4f m), "
              "max %.3f m (plain %.3f m)\n",
              r.final_p, plain.final_p, r.max_p, plain.max_p);
  EXPECT_LT(r.max_p, plain.max_p);
}
