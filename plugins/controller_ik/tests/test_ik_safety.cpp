// The IK baseline's guards in closed loop with the simulator (the same
// guards, parameters and metrics as the MPC's): a state estimate that turns
// unreliable or stops, a plan that stalls.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>

#include "test_support.hpp"

using namespace amflow;

namespace {

std::string pipeline(const std::string& controller, const std::string& controller_params,
                     const std::string& state_gate, const std::string& plan_gate, double duration) {
  return R"(amflow: 2
plugins: [sim_mujoco, task_peg, controller_ik, controller_wbmpc, test_gates]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 4 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: controller.command }
    params: { world: indoor, enable_lidar: false, enable_camera: false }
  sgate: { type: state_gate, inputs: { in: sim.ground_truth }, trigger: in, params: { )" +
         state_gate + R"( } }
  reference: { type: scripted_insertion, inputs: { task: sim.task, ee_pose: sim.ee_pose } }
  pgate: { type: plan_gate, inputs: { in: reference.ee_plan }, trigger: in, params: { )" +
         plan_gate + R"( } }
  controller:
    type: )" +
         controller + R"(
    inputs: { state: sgate.out, joints: sim.joints, ee_reference: pgate.out }
    params: { )" +
         controller_params + R"( }
record: [sim.ground_truth]
)";
}

struct Flight {
  double max_tilt_deg = 0, z_at = 0, z_end = 0;
  RunResult result;
};

/// Max tilt over the run, the height at `t_ref` and at the end (ground truth).
Flight fly(const std::string& text, double t_ref) {
  auto l = test::load_text(text);
  Flight f;
  f.result = l->run();
  EXPECT_EQ(f.result.status, RunStatus::kCompleted) << f.result.message;
  const Series& gt = test::series(l->recorder, "sim.ground_truth");
  for (std::size_t i = 0; i < gt.rows(); ++i) {
    f.max_tilt_deg =
        std::max(f.max_tilt_deg,
                 std::hypot(test::at(gt, i, "eta.x"), test::at(gt, i, "eta.y")) * 180 / M_PI);
    if (gt.t[i] <= t_ref) f.z_at = test::at(gt, i, "p.z");
    f.z_end = test::at(gt, i, "p.z");
  }
  return f;
}

}  // namespace

TEST(IkSafety, WhenTheStateTurnsUnreliableItHoldsThenDescends) {
  const Flight f = fly(pipeline("ik_controller", "hold_time: 1.0", "stop_at: 1.0, mode: unreliable",
                                "stop_at: 1000", 4.5),
                       2.1);
  const auto& m = f.result.metrics;
  EXPECT_EQ(m.at("controller.guard.state.events"), 1.0);
  EXPECT_NEAR(m.at("controller.guard.hold_seconds"), 1.0, 0.02);
  EXPECT_LT(f.max_tilt_deg, 10.0);
  // 2.4 s of descent at 0.3 m/s.
  EXPECT_LT(f.z_end, f.z_at - 0.45);
  EXPECT_GT(f.z_end, f.z_at - 1.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
}

TEST(IkSafety, WhenTheStateStopsItHoldsThenDescendsOpenLoop) {
  const Flight f = fly(
      pipeline("ik_controller", "hold_time: 1.0", "stop_at: 1.0, mode: drop", "stop_at: 1000", 4.0),
      2.1);
  const auto& m = f.result.metrics;
  std::printf("IK, no state from 1 s: max tilt %.2f deg, %.2f m lower at the end than at 2.1 s\n",
              f.max_tilt_deg, f.z_at - f.z_end);
  EXPECT_EQ(m.at("controller.guard.state.events"), 1.0);
  EXPECT_LT(f.z_end, f.z_at - 0.2);
  EXPECT_LT(f.max_tilt_deg, 30.0);
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0);
}

// The plan stops at 2 s: plan_timeout 1 s, hold 1 s, descent from ~4 s.
void expect_plan_stall_lands(const std::string& controller) {
  const Flight f =
      fly(pipeline(controller, "hold_time: 1.0", "stop_at: 1000", "stop_at: 2.0", 5.5), 4.0);
  const auto& m = f.result.metrics;
  EXPECT_EQ(m.at("controller.guard.plan.events"), 1.0) << controller;
  EXPECT_EQ(m.at("controller.guard.state.events"), 0.0) << controller;
  EXPECT_NEAR(m.at("controller.guard.hold_seconds"), 1.0, 0.02) << controller;
  EXPECT_NEAR(m.at("controller.guard.descend_seconds"), 1.5, 0.1) << controller;
  EXPECT_LT(f.z_end, f.z_at - 0.25) << controller;  // 1.5 s at 0.3 m/s
  EXPECT_LT(f.max_tilt_deg, 10.0) << controller;
  EXPECT_EQ(m.at("sim.bad_commands"), 0.0) << controller;
}

TEST(IkSafety, WhenThePlanStallsItHoldsThenDescends) { expect_plan_stall_lands("ik_controller"); }
TEST(WbmpcSafety, WhenThePlanStallsItHoldsThenDescends) { expect_plan_stall_lands("wbmpc"); }

TEST(SimBadCommands, AreCountedAndTheLastGoodCommandKeepsFlying) {
  // From 2 s a broken link multiplies the IK's force by 100: every command is
  // out of bounds; the simulator counts them and keeps the last good one.
  std::string text = pipeline("ik_controller", "", "stop_at: 1000", "stop_at: 1000", 2.5);
  text = std::regex_replace(text, std::regex("inputs: \\{ command: controller.command \\}"),
                            "inputs: { command: cgate.out }");
  text = std::regex_replace(
      text, std::regex("  controller:\n"),
      "  cgate: { type: command_gate, trigger: in, inputs: { in: controller.command }, params: { "
      "stop_at: 2.0, scale: 100 } }\n  controller:\n");
  const Flight f = fly(text, 2.0);
  const auto& m = f.result.metrics;
  // The IK at 200 Hz for 0.5 s: up to 100 commands, bad those with |f| > 0.45 N (30 measured).
  EXPECT_GT(m.at("sim.bad_commands"), 10.0);
  EXPECT_LE(m.at("sim.bad_commands"), 101.0);
  EXPECT_EQ(m.at("engine.faults"), 0.0);
  EXPECT_LT(f.max_tilt_deg, 10.0);  // 0.5 s on the last good command
}
