// The policy_diffusion plugin through the real loader and engine: the
// demonstration pipeline (handheld_sim + human_demonstrator + demo_recorder)
// writes a dataset, the diffusion_policy node closes the loop, and a bad
// checkpoint is a configuration error naming the file and the mismatch.
#include <cstdlib>
#include <regex>

#include "amflow/policy/dataset.hpp"
#include "amflow/policy/representation.hpp"
#include "test_support.hpp"

using namespace amflow;
using namespace amflow::policy;

namespace {

// The checkpoints, written by make_test_checkpoints in its own process (see there why).
std::string checkpoint(const std::string& name) {
  static const std::filesystem::path dir = [] {
    const auto d =
        std::filesystem::temp_directory_path() / "amflow-tests" / "policy_node_checkpoints";
    std::filesystem::create_directories(d);
    const std::string cmd = std::string(AMFLOW_MAKE_TEST_CHECKPOINTS) + " " + d.string();
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "failed: " << cmd;
    return d;
  }();
  return (dir / name).string();
}

std::string policy_pipeline(const std::string& ckpt, const std::string& extra = "") {
  return "amflow: 2\nplugins: [sim_mujoco, policy_diffusion]\nclock: { duration: 1.0, seed: 4 }\n"
         "nodes:\n"
         "  sim: { type: handheld_sim, params: { camera_rate: 10 }, inputs: { ee_plan: policy.ee_plan } }\n"
         "  policy:\n"
         "    type: diffusion_policy\n"
         "    rate: 10\n"
         "    latency: 0.05\n"
         "    inputs: { camera: sim.camera, ee_pose: sim.ee_pose, gripper: sim.gripper }\n"
         "    params: { checkpoint: " +
         ckpt + extra +
         " }\n"
         "record: [policy.ee_plan, sim.ee_pose]\n";
}

std::string configure_error(const std::string& yaml) {
  return test::config_error_of([&] {
    auto l = test::load_text(yaml);
    Engine e(l->graph, {});
  });
}

}  // namespace

TEST(DemoPipeline, RecordsASuccessfulHumanLikeDemonstration) {
  const auto dir = test::temp_dir("data");
  const std::string file = (dir / "demos.h5").string();
  auto l = test::load_text(R"(amflow: 2
plugins: [sim_mujoco, task_peg, policy_tools]
clock: { duration: 20.0, seed: 1000 }
nodes:
  sim: { type: handheld_sim, params: { camera_rate: 10 }, inputs: { ee_plan: demonstrator.ee_plan } }
  demonstrator: { type: human_demonstrator, rate: 50, inputs: { task: sim.task, ee_pose: sim.ee_pose } }
  recorder:
    type: demo_recorder
    rate: 10
    inputs: { camera: sim.camera, ee_pose: sim.ee_pose, gripper: sim.gripper,
              action: demonstrator.ee_plan, task: sim.task }
    params: { file: )" +
                           file + R"( }
)");
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("sim.inserted"), 1.0);
  EXPECT_EQ(r.metrics.at("collect.saved"), 1.0);
  const auto demos = read_demos(file);
  ASSERT_EQ(demos.size(), 1u);
  const Demo& d = demos[0];
  EXPECT_TRUE(d.success);
  EXPECT_EQ(d.seed, 1000u);
  EXPECT_EQ(d.width, 96);
  EXPECT_GT(d.size(), 40u);  // several seconds at 10 Hz
  EXPECT_EQ(static_cast<double>(d.size()), r.metrics.at("collect.samples"));
  EXPECT_NEAR(d.timestamp[1] - d.timestamp[0], 0.1, 1e-9);
  // The device follows the hand: observed and commanded poses agree within
  // the grip's lag; and the demonstration ends inside the hole region.
  double worst = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i)
    worst = std::max(
        worst, (demo_obs_pose(d, i).translation() - demo_action_pose(d, i).translation()).norm());
  EXPECT_LT(worst, 0.03);
  const Eigen::Vector3d last = demo_obs_pose(d, d.size() - 1).translation();
  EXPECT_NEAR(last.y(), d.hole_center[1], 0.03);
  EXPECT_NEAR(last.z(), d.hole_center[2], 0.03);
  // The image is not blank: the red rim or the wall is in view.
  int lo = 255, hi = 0;
  for (std::size_t i = 0; i < 96 * 96 * 3; ++i) {
    lo = std::min<int>(lo, d.rgb[i]);
    hi = std::max<int>(hi, d.rgb[i]);
  }
  EXPECT_GT(hi - lo, 60);
}

TEST(DiffusionPolicyNode, ClosesTheLoopOnTheHandheldDevice) {
  const std::string ckpt = checkpoint("good.pt");
  auto l = test::load_text(policy_pipeline(ckpt));
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_EQ(r.metrics.at("policy.nonfinite_chunks"), 0.0);
  std::size_t plans = 0;
  for (const auto& s : l->recorder.series())
    if (s->topic == "policy.ee_plan") plans = s->rows();
  EXPECT_EQ(plans, 2u);  // replan_every 6 at 10 Hz: chunks from the observations at 0 and 0.6 s
  for (const auto& n : r.nodes)
    if (n.name == "policy") {
      EXPECT_EQ(n.overruns, 0u);
    }
}

TEST(DiffusionPolicyNode, MissingCheckpointIsAConfigErrorNamingTheFile) {
  const std::string e = configure_error(policy_pipeline("/no/such/policy.pt"));
  EXPECT_TRUE(std::regex_search(e, std::regex("nodes.policy.params.checkpoint: configure failed: "
                                              "checkpoint '/no/such/policy.pt' does not exist")))
      << e;
}

TEST(DiffusionPolicyNode, WrongActionDimIsAConfigError) {
  const std::string ckpt = checkpoint("action7.pt");
  const std::string e = configure_error(policy_pipeline(ckpt));
  EXPECT_TRUE(std::regex_search(e, std::regex("nodes.policy.params.checkpoint: configure failed: "
                                              "checkpoint '.*action7.pt' has action_dim 7 and "
                                              "lowdim_dim 10; diffusion_policy needs 10 and 10")))
      << e;
}

TEST(DiffusionPolicyNode, WrongNormaliserIsAConfigError) {
  const std::string ckpt = checkpoint("lowdim9.pt");
  const std::string e = configure_error(policy_pipeline(ckpt));
  EXPECT_TRUE(std::regex_search(e, std::regex("nodes.policy.params.checkpoint: configure failed: "
                                              "checkpoint '.*lowdim9.pt': normaliser "
                                              "'normalizer.lowdim_scale' has shape \\[9\\]")))
      << e;
}

TEST(DiffusionPolicyNode, WrongImageSizeIsAConfigError) {
  const std::string ckpt = checkpoint("good.pt");
  const std::string e =
      configure_error(policy_pipeline(ckpt, ", image_width: 64, image_height: 64"));
  EXPECT_TRUE(std::regex_search(e, std::regex("nodes.policy.params.image_width: configure failed: "
                                              "checkpoint '.*good.pt' was trained on 96x96 images "
                                              "but this node receives 64x64")))
      << e;
}

TEST(DiffusionPolicyNode, RateMustMatchTheTrainingRate) {
  const std::string ckpt = checkpoint("good.pt");
  std::string yaml = policy_pipeline(ckpt);
  yaml = std::regex_replace(yaml, std::regex("rate: 10\\n"), "rate: 20\n");
  const std::string e = configure_error(yaml);
  EXPECT_TRUE(std::regex_search(
      e, std::regex("the node's rate \\(20.0+ Hz\\) must be the observation rate 10.0+ Hz")))
      << e;
}
