// The MPC node's fallback and guards in closed loop with the simulator:
// a QP forced to fail, a state estimate that stops, a plan that stalls.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>

#include "test_support.hpp"

using namespace amflow;

namespace {

/// Hover at the start pose (no reference moves), `controller_params` and the
/// state through a test gate.
std::string pipeline(const std::string& controller_params, const std::string& gate, double duration,
                     const std::string& world = "outdoor_field") {
  return R"(amflow: 2
plugins: [sim_mujoco, task_peg, controller_wbmpc, test_gates]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 4 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: controller.command }
    params: { world: )" +
         world + R"(, enable_lidar: false, enable_camera: false }
  gate: { type: state_gate, inputs: { in: sim.ground_truth }, trigger: in, params: { )" +
         gate +
         R"( } }
  reference: { type: scripted_insertion, inputs: { task: sim.task, ee_pose: sim.ee_pose },
               params: { start_delay: 60 } }
  controller:
    type: wbmpc
    inputs: { state: gate.out, joints: sim.joints, ee_reference: reference.ee_plan }
    params: { )" +
         controller_params + R"( }
record: [sim.ground_truth, controller.command, controller.mode]
)";
}

struct Flight {
  double max_tilt_deg = 0, max_position_error = 0, z_start = 0, z_end = 0;
  double max_abs_f = 0, max_abs_tau = 0;
  RunResult result;
};

/// Tilt and distance from the pose at t0 (ground truth) from t0 on.
Flight fly(const std::string& text, double t0 = 0.5) {
  auto l = test::load_text(text);
  Flight f;
  f.result = l->run();
  EXPECT_EQ(f.result.status, RunStatus::kCompleted) << f.result.message;
  const Series& gt = test::series(l->recorder, "sim.ground_truth");
  Eigen::Vector3d p0 = Eigen::Vector3d::Constant(NAN);
  for (std::size_t i = 0; i < gt.rows(); ++i) {
    if (gt.t[i] < t0) continue;
    const Eigen::Vector3d p(test::at(gt, i, "p.x"), test::at(gt, i, "p.y"), test::at(gt, i, "p.z"));
    if (!p0.allFinite()) {
      p0 = p;
      f.z_start = p.z();
    }
    f.max_position_error = std::max(f.max_position_error, (p - p0).norm());
    f.max_tilt_deg =
        std::max(f.max_tilt_deg,
                 std::hypot(test::at(gt, i, "eta.x"), test::at(gt, i, "eta.y")) * 180 / M_PI);
    f.z_end = p.z();
  }
  const Series& c = test::series(l->recorder, "controller.command");
  for (std::size_t i = 0; i < c.rows(); ++i)
    for (const char* k : {"f.x", "f.y", "f.z"})
      f.max_abs_f = std::max(f.max_abs_f, std::abs(test::at(c, i, k)));
  for (std::size_t i = 0; i < c.rows(); ++i)
    for (const char* k : {"tau.x", "tau.y", "tau.z"})
      f.max_abs_tau = std::max(f.max_abs_tau, std::abs(test::at(c, i, k)));
  return f;
}

const char* kNoGate = "stop_at: 1000";

}  // namespace

TEST(WbmpcSafety, WhenEveryQpFailsThePdFallbackHoldsWhereTheOldFallbackDiverges) {
  // From 1 s on every QP is declared failed, in the outdoor wind. The PD
  // fallback holds the pose; the old one (shifted solution, then hover with
  // no feedback at all) drifts off and tips over.
  const std::string fail = "inject_qp_failure_window: [1.0, 100.0]";
  const Flight pd = fly(pipeline(fail, kNoGate, 6.0));
  const Flight old = fly(pipeline(fail + ", fallback: shifted", kNoGate, 6.0));
  EXPECT_GT(pd.result.metrics.at("controller.fallbacks"), 350.0);
  EXPECT_NEAR(pd.result.metrics.at("controller.fallback_seconds"), 5.0, 0.05);
  EXPECT_LT(pd.max_tilt_deg, 10.0);
  EXPECT_LT(pd.max_position_error, 0.15);
  EXPECT_EQ(pd.result.metrics.at("sim.bad_commands"), 0.0);
  EXPECT_LE(pd.max_abs_f, 15.0);
  EXPECT_LE(pd.max_abs_tau, 2.0);
  EXPECT_TRUE(old.max_tilt_deg > 30.0 || old.max_position_error > 1.0)
      << "old fallback: tilt " << old.max_tilt_deg << " deg, drift " << old.max_position_error;
  std::printf(
      "QP failing from 1 s, 5 s: PD fallback tilt %.2f deg, drift %.3f m; old fallback "
      "tilt %.1f deg, drift %.2f m\n",
      pd.max_tilt_deg, pd.max_position_error, old.max_tilt_deg, old.max_position_error);
}

TEST(WbmpcSafety, ReturnsToTheMpcWithoutAStepWhenTheQpRecovers) {
  auto l = test::load_text(pipeline("inject_qp_failure_window: [1.0, 2.0]", kNoGate, 3.0));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.metrics.at("controller.fallback_seconds"), 1.0, 0.02);
  // The cross-fade: no step in the torque larger than a fraction of its range.
  const Series& c = test::series(l->recorder, "controller.command");
  double max_jump = 0;
  for (std::size_t i = 1; i < c.rows(); ++i)
    if (c.t[i] > 0.6)
      for (const char* k : {"tau.x", "tau.y"})
        max_jump = std::max(max_jump, std::abs(test::at(c, i, k) - test::at(c, i - 1, k)));
  EXPECT_LT(max_jump, 0.3);
  const Series& m = test::series(l->recorder, "controller.mode");
  EXPECT_EQ(test::at(m, m.rows() - 1, "value"), 0.0);  // back on the MPC
}

TEST(WbmpcSafety, WhenTheStateTurnsUnreliableItHoldsThenDescends) {
  // From 1 s the state is flagged unreliable: attitude and rates still fly
  // (velocity damping, no position); hold 1 s, then 0.3 m/s down.
  const Flight f = fly(pipeline("hold_time: 1.0", "stop_at: 1.0, mode: unreliable", 4.5, "indoor"));
  const auto& m = f.result.metrics;
  EXPECT_EQ(m.at("controller.guard.state.events"), 1.0);
  EXPECT_NEAR(m.at("controller.guard.hold_seconds"), 1.0, 0.02);
  EXPECT_NEAR(m.at("controller.guard.descend_seconds"), 4.5 - 2.1, 0.05);
  EXPECT_LT(f.max_tilt_deg, 10.0);
  // 2.4 s at 0.3 m/s: ~0.7 m lower (velocity control, no position feedback).
  EXPECT_LT(f.z_end, f.z_start - 0.45);
  EXPECT_GT(f.z_end, f.z_start - 1.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
}

TEST(WbmpcSafety, WhenTheStateStopsItHoldsThenDescendsOpenLoop) {
  // No state at all from 1 s: no feedback is possible; hover thrust, then
  // 5% below it until dead reckoning says 0.3 m/s down, then hover thrust.
  const Flight f = fly(pipeline("hold_time: 1.0", "stop_at: 1.0, mode: drop", 4.0, "indoor"));
  const auto& m = f.result.metrics;
  std::printf("MPC, no state from 1 s: max tilt %.2f deg, %.2f m lower at the end\n",
              f.max_tilt_deg, f.z_start - f.z_end);
  EXPECT_EQ(m.at("controller.guard.state.events"), 1.0);
  EXPECT_LT(f.z_end, f.z_start - 0.2);
  EXPECT_LT(f.max_tilt_deg, 30.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
}

TEST(WbmpcSafety, ANonFiniteStateIsTreatedAsStaleNeverPropagated) {
  const Flight f = fly(pipeline("hold_time: 5.0", "stop_at: 1.0, mode: nan", 2.5, "indoor"));
  const auto& m = f.result.metrics;
  EXPECT_EQ(m.at("controller.guard.state.events"), 1.0);
  EXPECT_GT(m.at("controller.bad_inputs"), 0.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
  EXPECT_LT(f.max_tilt_deg, 10.0);
}

TEST(WbmpcSafety, SilentServosHoldTheArmAndTheMpcResumesWithoutASwing) {
  // The insertion reference moves the EE from 0.5 s; the encoders fall
  // silent for 2 s. The arm is held, the MPC plans with it held (no QP
  // failure), the joint state is predicted between samples, and when the
  // encoders answer again the arm's reference moves on smoothly (it used
  // to jump 0.65 rad in one step and flip the vehicle: fault campaign,
  // servo_silent, seed 102).
  std::string text = pipeline("", kNoGate, 5.0, "indoor");
  text = std::regex_replace(text, std::regex("start_delay: 60"), "start_delay: 0.5");
  text += "faults:\n  silent: { output: sim.joints, kind: drop, window: [1.0, 3.0] }\n";
  const Flight f = fly(text);
  const auto& m = f.result.metrics;
  EXPECT_EQ(m.at("controller.guard.joints.events"), 1.0);
  EXPECT_NEAR(m.at("controller.guard.joints.seconds"), 1.9, 0.05);
  EXPECT_NEAR(m.at("controller.joint_steps_predicted"), 200.0, 3.0);
  EXPECT_EQ(m.at("controller.fallbacks"), 0.0);
  EXPECT_LT(f.max_tilt_deg, 10.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
  // The held reference is constant while held; no step after the return.
  auto l = test::load_text(text);
  ASSERT_EQ(l->run().status, RunStatus::kCompleted);
  const Series& c = test::series(l->recorder, "controller.command");
  double held_motion = 0, max_step = 0;
  for (std::size_t i = 1; i < c.rows(); ++i)
    for (int j = 0; j < 4; ++j) {
      const std::string k = "q_ref[" + std::to_string(j) + "]";
      const double d = std::abs(test::at(c, i, k) - test::at(c, i - 1, k));
      if (c.t[i] > 1.15 && c.t[i] < 2.95) held_motion = std::max(held_motion, d);
      if (c.t[i] > 2.95) max_step = std::max(max_step, d);
    }
  EXPECT_LT(held_motion, 1e-12);
  EXPECT_LT(max_step, 0.05);
  std::printf("servos silent 1-3 s: max tilt %.2f deg, largest q_ref step after %.4f rad\n",
              f.max_tilt_deg, max_step);
}

TEST(WbmpcSafety, TheGuardsChangeNothingWithoutAFault) {
  const Flight f = fly(pipeline("", kNoGate, 3.0, "indoor"));
  const auto& m = f.result.metrics;
  for (const char* g : {"state", "plan", "joints"})
    EXPECT_EQ(m.at(std::string("controller.guard.") + g + ".events"), 0.0) << g;
  EXPECT_EQ(m.at("controller.fallbacks"), 0.0);
  EXPECT_EQ(m.at("controller.commands_clamped"), 0.0);
  EXPECT_LT(f.max_position_error, 0.05);
}

TEST(WbmpcSafety, RejectsBadGuardParametersAtTheirLocation) {
  const std::string e =
      test::config_error_of([] { test::load_text(pipeline("state_timeout: 0", kNoGate, 1.0)); });
  EXPECT_TRUE(std::regex_search(
      e, std::regex("nodes.controller.params.state_timeout: value 0.0 is out of range")))
      << e;
}
