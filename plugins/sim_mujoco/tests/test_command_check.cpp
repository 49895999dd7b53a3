// What the simulator node accepts as a command (sim.bad_commands counts the rest).
#include <gtest/gtest.h>

#include <limits>
#include <regex>

#include "command_check.hpp"

using namespace amflow;

namespace {
sim::CommandBounds bounds() {
  sim::CommandBounds b;
  b.q_lower = {-1.0, -1.0};
  b.q_upper = {1.0, 1.0};
  return b;
}
msgs::WholeBodyCommand good() {
  msgs::WholeBodyCommand c;
  c.f = {1, 2, 3};
  c.tau = {0.1, 0, 0};
  c.q_ref = {0.5, -0.5};
  c.gripper_width = 0.02;
  return c;
}
std::string problem(const msgs::WholeBodyCommand& c) {
  const char* p = sim::command_problem(c, bounds());
  return p ? p : "";
}
}  // namespace

TEST(CommandCheck, AcceptsAFiniteCommandWithinTheLimits) { EXPECT_EQ(problem(good()), ""); }

TEST(CommandCheck, NamesWhatIsWrong) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto c = good();
  c.tau.y() = nan;
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("non-finite force, torque")));
  c = good();
  c.q_ref[1] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("non-finite joint reference")));
  c = good();
  c.f = {30, 30, 30};  // |f| = 52 N > 45 N
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("force beyond max_command_force")));
  c = good();
  c.tau = {8, 8, 0};
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("torque beyond max_command_torque")));
  c = good();
  c.q_ref[0] = 1.01;
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("joint reference beyond the joint limits")));
  c = good();
  c.q_ref.pop_back();
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("wrong size")));
  c = good();
  c.gripper_width = -0.01;
  EXPECT_TRUE(std::regex_search(problem(c), std::regex("gripper width")));
}
