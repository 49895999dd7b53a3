// The wbmpc node through the real engine: closed loop with the simulator on
// the scripted insertion, and configuration errors located at the parameter.
#include <regex>

#include "test_support.hpp"

using namespace amflow;

namespace {
std::string pipeline(const std::string& controller_params, double duration,
                     const std::string& world = "indoor") {
  return R"(amflow: 1
plugins: [sim_mujoco, task_peg, controller_wbmpc]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 4 }
nodes:
  sim: { type: mujoco_sim, params: { world: )" + world + R"(, enable_lidar: false, enable_camera: false } }
  reference: { type: scripted_insertion }
  controller: { type: wbmpc, params: { )" +
         controller_params + R"( } }
  metrics: { type: task_metrics, params: { start_time: 0.5 } }
edges:
  - sim.task -> reference.task
  - sim.ee_pose -> reference.ee_pose
  - sim.ground_truth -> controller.state
  - sim.joints -> controller.joints
  - reference.ee_plan -> controller.ee_reference
  - controller.command -> sim.command
  - sim.ee_pose -> metrics.ee_pose
  - reference.ee_plan -> metrics.ee_reference
  - sim.ground_truth -> metrics.base_state
  - sim.task -> metrics.task
)";
}
}  // namespace

TEST(WbmpcNode, InsertsTheStickOnTheScriptedReference) {
  auto l = test::load_text(pipeline("horizon: 20", 11.0));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("success"), 1.0);
  EXPECT_LT(r.metrics.at("norm_ee_error"), 0.05);
  EXPECT_LT(r.metrics.at("max_tilt_deg"), 4.0);
  EXPECT_EQ(r.metrics.at("controller.fallbacks"), 0.0);
  EXPECT_EQ(r.metrics.at("engine.faults"), 0.0);
}

TEST(WbmpcNode, WithoutServoOffsetCompensationTheArmSagsBelowTheTarget) {
  // The simulator's servos sag under gravity (finite stiffness); the paper's
  // model q' = k_q (q_ref - q) does not know it. This is why the node
  // estimates the offset: without it the tip misses the 50 mm hole.
  auto l = test::load_text(pipeline("servo_offset_time_constant: 0", 11.0));
  const RunResult r = l->run();
  EXPECT_GT(r.metrics.at("mean_ee_error_m"), 0.01);
}

TEST(WbmpcNode, TheForceObserverRemovesTheWindOffset) {
  // Outdoors a steady wind pushes the base; the MPC's model has no wind
  // term. With the observer the EE error is well below the run without it
  // (20 paired seeds: rho_ee 0.0026 against 0.0066).
  auto on = test::load_text(pipeline("horizon: 20", 11.0, "outdoor_field"));
  auto off = test::load_text(pipeline("force_disturbance_time_constant: 0", 11.0, "outdoor_field"));
  const RunResult a = on->run();
  const RunResult b = off->run();
  ASSERT_EQ(a.status, RunStatus::kCompleted) << a.message;
  ASSERT_EQ(b.status, RunStatus::kCompleted) << b.message;
  EXPECT_GT(a.metrics.at("controller.force_disturbance[0]"), 0.1);  // it sees the wind
  EXPECT_EQ(b.metrics.at("controller.force_disturbance[0]"), 0.0);
  EXPECT_LT(a.metrics.at("mean_ee_error_m"), 0.75 * b.metrics.at("mean_ee_error_m"));
  EXPECT_EQ(a.metrics.at("success"), 1.0);
}

TEST(WbmpcNode, RejectsBadParametersAtTheirLocation) {
  const std::string q0 = test::config_error_of([] {
    auto l = test::load_text(pipeline("q0: [0, 3.0, -0.6, 0.3]", 1.0));
    Engine e(l->graph, {});
  });
  EXPECT_TRUE(std::regex_search(q0, std::regex("pipeline.yaml:7:44: error: nodes.controller.params.q0: configure failed: "
                                               "q0\\[1\\] = 3.0+ rad is outside joint 'shoulder_pitch' limits")))
      << q0;
  const std::string dt = test::config_error_of([] { test::load_text(pipeline("dt: 0", 1.0)); });
  EXPECT_TRUE(std::regex_search(dt, std::regex("nodes.controller.params.dt: value 0.0 is out of range \\[0.001"))) << dt;
  const std::string w = test::config_error_of([] { test::load_text(pipeline("w_velocity: [1, -1, 1]", 1.0)); });
  EXPECT_TRUE(std::regex_search(w, std::regex("w_velocity\\[1\\]: value -1.0 is out of range >= 0.0"))) << w;
  const std::string n = test::config_error_of([] { test::load_text(pipeline("horizon: 0", 1.0)); });
  EXPECT_TRUE(std::regex_search(n, std::regex("horizon: value 0.0 is out of range \\[1.0, 200.0\\]"))) << n;
}
