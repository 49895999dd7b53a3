// The wbmpc node through the real engine: closed loop with the simulator on
// the scripted insertion, and configuration errors located at the parameter.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>

#include "test_support.hpp"

using namespace amflow;

namespace {
std::string pipeline(const std::string& controller_params, double duration,
                     const std::string& world = "indoor") {
  return R"(amflow: 2
plugins: [sim_mujoco, task_peg, controller_wbmpc]
clock: { duration: )" +
         std::to_string(duration) + R"(, seed: 4 }
nodes:
  sim:
    type: mujoco_sim
    inputs: { command: controller.command }
    params: { world: )" +
         world + R"(, enable_lidar: false, enable_camera: false }
  reference: { type: scripted_insertion, inputs: { task: sim.task, ee_pose: sim.ee_pose } }
  controller:
    type: wbmpc
    inputs: { state: sim.ground_truth, joints: sim.joints, ee_reference: reference.ee_plan }
    params: { )" +
         controller_params + R"( }
  metrics:
    type: task_metrics
    inputs: { ee_pose: sim.ee_pose, ee_reference: reference.ee_plan, base_state: sim.ground_truth,
              task: sim.task }
    params: { start_time: 0.5 }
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

TEST(WbmpcNode, StartsFromTheSagTheServosHoldSoTheArmDoesNotDrop) {
  // The simulator's arm starts at rest, its servos holding goals past the
  // joints by their gravity sag, and reports those goals. Started from
  // position - goal, the offset estimate sends the held goals at once; from
  // 0 the arm drops by the sag until the observer has learnt it.
  auto first_second = [](const std::string& params) {
    std::string text = pipeline(params, 1.0);
    text = std::regex_replace(text, std::regex("start_time: 0.5"), "start_time: 0.0");
    auto l = test::load_text(text);
    const RunResult r = l->run();
    EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
    return r.metrics.at("mean_ee_error_m");
  };
  const double seeded = first_second("servo_offset_from_reference: true");
  const double from_zero = first_second("servo_offset_from_reference: false");
  EXPECT_LT(seeded, 0.5 * from_zero)
      << "seeded " << seeded << " m, from zero " << from_zero << " m";
  EXPECT_LT(seeded, 0.01);
}

TEST(WbmpcNode, TheReferenceGovernorBoundsThePushIntoTheWall) {
  // A plan that goes on pushing after the gripper has met the wall face (the
  // scripted insertion 45 cm deep: the stick is shorter): without the
  // governor the MPC pushes at its force limit and the wall's reaction on
  // the stick, below the centre of mass, pitches the vehicle over its
  // torque authority (21 deg measured, then thrown back); with it the push
  // stays a few newtons and the vehicle level.
  auto run = [](double max_ee_error, double* max_fx) {
    // The 2 cm governor alone: the contact governor (contact_aware_observer,
    // the test below) bounds the push too, to 2.4 N here with no governor.
    std::string text = pipeline(
        "max_ee_error: " + std::to_string(max_ee_error) + ", contact_aware_observer: false", 12.0);
    text =
        std::regex_replace(text, std::regex("type: scripted_insertion"),
                           "type: scripted_insertion, params: { depth: 0.45, insert_speed: 0.1 }");
    text += "record: [sim.ground_truth, controller.command]\n";
    auto l = test::load_text(text);
    const RunResult r = l->run();
    EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
    double tilt = 0.0;
    *max_fx = 0.0;
    const Series& gt = test::series(l->recorder, "sim.ground_truth");
    for (std::size_t i = 0; i < gt.rows(); ++i)
      tilt = std::max(tilt, std::hypot(test::at(gt, i, "eta.x"), test::at(gt, i, "eta.y")));
    const Series& cmd = test::series(l->recorder, "controller.command");
    for (std::size_t i = 0; i < cmd.rows(); ++i)
      *max_fx = std::max(*max_fx, std::abs(test::at(cmd, i, "f.x")));
    return tilt * 180.0 / M_PI;
  };
  double fx_free = 0, fx_governed = 0;
  const double tilt_free = run(0.0, &fx_free);
  const double tilt_governed = run(0.02, &fx_governed);
  EXPECT_GT(tilt_free, 15.0);  // measured 21 deg, f.x at its 15 N limit
  EXPECT_LT(tilt_governed, 10.0) << "free " << tilt_free << " deg";  // measured 7.0 deg
  EXPECT_LT(fx_governed, 0.6 * fx_free);                             // 5.5 N against 15 N
}

TEST(WbmpcNode, HeldAgainstTheWallTheForceObserverLearnsNoPushAndThePushStaysSmall) {
  // Outdoors (the wind blows along the push), a plan whose end is 3 cm past
  // where the gripper meets the wall face (the 18 cm stick 21 cm deep): a
  // lead within the governor's 2 cm, so the governor does not pause the
  // observer. Held there, the observed force is the vehicle's own push and
  // the observer of before integrates it (measured: estimate -2.3 N in x,
  // against the wind's +0.5 N; push 2.9 N, the mechanism of the flips of
  // outdoor seeds 366, 529, 585 in docs/controllers.md). The contact-aware
  // observer and governor (the default) keep the wind's estimate and the
  // push small (measured +0.3 N, 0.44 N).
  struct Out {
    double d_x, max_push, tilt_deg, blocked;
  };
  auto run = [](bool aware) {
    std::string text =
        pipeline(std::string("contact_aware_observer: ") + (aware ? "true" : "false"), 12.0,
                 "outdoor_field");
    text =
        std::regex_replace(text, std::regex("type: scripted_insertion"),
                           "type: scripted_insertion, params: { depth: 0.21, insert_speed: 0.1 }");
    text += "record: [sim.ground_truth, controller.command]\n";
    auto l = test::load_text(text);
    const RunResult r = l->run();
    EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
    Out o{r.metrics.at("controller.force_disturbance[0]"), 0.0, 0.0,
          r.metrics.at("controller.observer_blocked_fraction")};
    const Series& gt = test::series(l->recorder, "sim.ground_truth");
    for (std::size_t i = 0; i < gt.rows(); ++i)
      o.tilt_deg =
          std::max(o.tilt_deg,
                   std::hypot(test::at(gt, i, "eta.x"), test::at(gt, i, "eta.y")) * 180.0 / M_PI);
    const Series& cmd = test::series(l->recorder, "controller.command");
    for (std::size_t i = 0; i < cmd.rows(); ++i)
      o.max_push = std::max(o.max_push, test::at(cmd, i, "f.x"));
    return o;
  };
  const Out aware = run(true), plain = run(false);
  std::printf("aware: d.x %.3f N, push %.2f N, tilt %.2f deg, blocked %.3f\n", aware.d_x,
              aware.max_push, aware.tilt_deg, aware.blocked);
  std::printf("plain: d.x %.3f N, push %.2f N, tilt %.2f deg, blocked %.3f\n", plain.d_x,
              plain.max_push, plain.tilt_deg, plain.blocked);
  EXPECT_GT(aware.blocked, 0.2);  // it does see the wall (measured 0.48)
  EXPECT_EQ(plain.blocked, 0.0);
  EXPECT_LT(plain.d_x, -1.0);  // wound up: a "wind" into the wall
  EXPECT_GT(aware.d_x, 0.0);   // the wind's sign kept
  EXPECT_LT(aware.max_push, 0.5 * plain.max_push);
  EXPECT_LT(aware.tilt_deg, plain.tilt_deg);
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
  EXPECT_TRUE(std::regex_search(
      q0, std::regex("pipeline.yaml:13:19: error: nodes.controller.params.q0: configure failed: "
                     "q0\\[1\\] = 3.0+ rad is outside joint 'shoulder_pitch' limits")))
      << q0;
  const std::string dt = test::config_error_of([] { test::load_text(pipeline("dt: 0", 1.0)); });
  EXPECT_TRUE(std::regex_search(
      dt, std::regex("nodes.controller.params.dt: value 0.0 is out of range \\[0.001")))
      << dt;
  const std::string w =
      test::config_error_of([] { test::load_text(pipeline("w_velocity: [1, -1, 1]", 1.0)); });
  EXPECT_TRUE(
      std::regex_search(w, std::regex("w_velocity\\[1\\]: value -1.0 is out of range >= 0.0")))
      << w;
  const std::string n = test::config_error_of([] { test::load_text(pipeline("horizon: 0", 1.0)); });
  EXPECT_TRUE(
      std::regex_search(n, std::regex("horizon: value 0.0 is out of range \\[1.0, 200.0\\]")))
      << n;
  const std::string c = test::config_error_of([] {
    auto l = test::load_text(pipeline("contact_ee_error: 0.01, contact_max_ee_error: 0.005", 1.0));
    Engine e(l->graph, {});
  });
  EXPECT_TRUE(std::regex_search(
      c, std::regex("nodes.controller.params.contact_max_ee_error: configure failed: "
                    "contact_max_ee_error = 0.005.* m must exceed contact_ee_error = 0.01")))
      << c;
}
