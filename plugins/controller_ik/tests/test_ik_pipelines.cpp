// End to end through the real loader and engine: base_hold hovering indoors
// and the IK baseline inserting the stick with the scripted reference.
#include <cmath>
#include <regex>
#include <string>

#include "test_support.hpp"

using namespace amflow;

namespace {
std::string source_file(const std::string& rel) {
  return std::string(AMFLOW_SOURCE_DIR) + "/" + rel;
}
}  // namespace

TEST(IkPipelines, HoverIndoorHoldsTheBaseWithinTwoCentimetres) {
  const std::string file = source_file("pipelines/hover_indoor.yaml");
  auto l = test::load_file(file);
  const RunResult r = l->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.sim_time.seconds(), 5.0, 0.01);
  EXPECT_LT(r.metrics.at("hold.max_position_error"), 0.02);
}

TEST(IkPipelines, BaseHoldRejectsIndoorGustsThatMoveTheUncontrolledVehicle) {
  // Indoors the start is a steady hover, so holding it proves little: switch
  // the sim's gusts on and compare with the same gusts and no controller.
  const std::string file = source_file("pipelines/hover_indoor.yaml");
  LoadOptions o;
  o.sets = {"nodes.sim.params.wind=on"};
  const RunResult held = test::load_file(file, o)->run();
  o.sets.push_back("nodes.hold.params.max_force=0");
  o.sets.push_back("nodes.hold.params.max_torque=0");
  const RunResult open_loop = test::load_file(file, o)->run();
  ASSERT_EQ(held.status, RunStatus::kCompleted) << held.message;
  ASSERT_EQ(open_loop.status, RunStatus::kCompleted) << open_loop.message;
  std::printf("wind: held max error %.4f m, open loop %.4f m\n",
              held.metrics.at("hold.max_position_error"),
              open_loop.metrics.at("hold.max_position_error"));
  EXPECT_LT(held.metrics.at("hold.max_position_error"), 0.05);
  EXPECT_GT(open_loop.metrics.at("hold.max_position_error"),
            2.0 * held.metrics.at("hold.max_position_error"));
}

TEST(IkPipelines, BaseHoldFliesToAnOffsetTargetAndSettles) {
  const std::string file = source_file("pipelines/hover_indoor.yaml");
  LoadOptions o;
  o.sets = {"nodes.hold.params.target=[0.2, -0.1, 1.55]", "nodes.hold.params.yaw=0.3"};
  const RunResult r = test::load_file(file, o)->run();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  EXPECT_NEAR(r.metrics.at("hold.max_position_error"), std::sqrt(0.03), 1e-3);  // the start
  EXPECT_LT(r.metrics.at("hold.final_position_error"), 0.01);
}

TEST(IkPipelines, IkControllerInsertsTheStickOnTenSeeds) {
  // The README's pipeline (ground truth as the state: the estimators come
  // later). The scripted path ends its insertion at ~8-9 s on these seeds;
  // its 12 s leave a margin. Every seed checked so far succeeds.
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 10u}) {
    LoadOptions o;
    o.seed = seed;
    auto l =
        test::load_file(source_file("plugins/controller_ik/pipelines/peg_insertion_ik.yaml"), o);
    const RunResult r = l->run();
    ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
    std::printf(
        "seed %llu: success %g insertion_time %.2f norm_ee_error %.4f max_tilt_deg %.2f "
        "ik_residual_mean %.4f\n",
        static_cast<unsigned long long>(seed), r.metrics.at("success"),
        r.metrics.at("insertion_time"), r.metrics.at("norm_ee_error"), r.metrics.at("max_tilt_deg"),
        r.metrics.at("ctrl.ik_residual_mean"));
    EXPECT_EQ(r.metrics.at("success"), 1.0) << "seed " << seed;
    EXPECT_LT(r.metrics.at("max_tilt_deg"), 4.0) << "seed " << seed;
    EXPECT_EQ(r.metrics.at("ctrl.ik_failures"), 0.0) << "seed " << seed;
  }
}

TEST(IkPipelines, NonPositiveInertiaIsRejectedAtTheParameter) {
  const std::string file = source_file("pipelines/hover_indoor.yaml");
  LoadOptions o;
  o.sets = {"nodes.hold.params.inertia=[0.05, 0.0, 0.3]"};
  const std::string what = test::config_error_of([&] {
    auto l = test::load_file(file, o);
    Engine engine(l->graph, {});  // configure() runs here
  });
  EXPECT_TRUE(std::regex_search(
      what, std::regex("nodes.hold.params.inertia: configure failed: inertia: every component "
                       "must be > 0 kg m\\^2")))
      << what;
}
