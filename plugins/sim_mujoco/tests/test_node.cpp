// The mujoco_sim node through the real engine: every sensor at its own rate,
// and bad configuration reported at the parameter that caused it.
#include <regex>

#include "test_support.hpp"

using namespace amflow;

TEST(MujocoSimNode, PublishesEverySensorAtItsRate) {
  auto l = test::load_text(R"(amflow: 2
plugins: [sim_mujoco]
clock: { duration: 1.0, seed: 2 }
nodes:
  sim: { type: mujoco_sim, params: { world: outdoor_field, camera_rate: 15 } }
record: [sim.imu, sim.mocap, sim.lidar, sim.camera, sim.ground_truth, sim.joints, sim.task]
)");
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  std::map<std::string, std::size_t> rows;
  for (const auto& s : l->recorder.series()) rows[s->topic] = s->rows();
  EXPECT_EQ(rows["sim.imu"], 200u);
  EXPECT_NEAR(static_cast<double>(rows["sim.mocap"]), 100.0,
              1.0);  // the first ones wait for the latency
  EXPECT_EQ(rows["sim.lidar"], 10u);
  EXPECT_EQ(rows["sim.camera"], 15u);
  EXPECT_EQ(rows["sim.ground_truth"], 200u);
  EXPECT_GE(rows["sim.joints"], 100u);
  EXPECT_EQ(rows["sim.task"], 200u);
  // The LiDAR scans carry ~20k points (recorded as their count).
  for (const auto& s : l->recorder.series()) {
    if (s->topic == "sim.lidar") {
      const auto col = std::find(s->columns.begin(), s->columns.end(), "num_points");
      ASSERT_NE(col, s->columns.end());
      EXPECT_GT(s->values[static_cast<std::size_t>(col - s->columns.begin())], 15000.0);
    }
  }
}

TEST(MujocoSimNode, RejectsASensorRateThePhysicsCannotServe) {
  const std::string msg = test::config_error_of([] {
    auto l = test::load_text(R"(amflow: 2
plugins: [sim_mujoco]
nodes:
  sim: { type: mujoco_sim, params: { timestep: 0.005, imu_rate: 400 } }
)");
    Engine e(l->graph, {});
  });
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("pipeline.yaml:4:65: error: nodes.sim.params.imu_rate: configure "
                      "failed: imu_rate = 400.0+ Hz is above the physics rate 200.0+ Hz")))
      << msg;
}

TEST(MujocoSimNode, UnknownWorldListsTheValidOnes) {
  const std::string msg = test::config_error_of([] {
    test::load_text(
        "amflow: 2\nplugins: [sim_mujoco]\nnodes:\n  sim: { type: mujoco_sim, params: { world: "
        "outdor_field } }\n");
  });
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("nodes.sim.params.world: 'outdor_field' is not a valid choice; did you "
                      "mean 'outdoor_field'\\?; valid: indoor, outdoor_field")))
      << msg;
}

TEST(MujocoSimNode, MissingModelFileIsNamed) {
  const auto dir = test::temp_dir("models");
  const std::string msg = test::config_error_of([&] {
    auto l = test::load_text(
        "amflow: 2\nplugins: [sim_mujoco]\nnodes:\n  sim: { type: mujoco_sim, params: { "
        "models_dir: " +
        dir.string() + " } }\n");
    Engine e(l->graph, {});
  });
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("nodes.sim.params.models_dir: configure failed: .*cannot open model "
                      "file '" +
                      dir.string() + "/indoor.xml'")))
      << msg;
}
