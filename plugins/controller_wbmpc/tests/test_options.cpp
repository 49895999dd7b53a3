// Bad options are rejected with a message that names the field.
#include <gtest/gtest.h>

#include <functional>
#include <regex>

#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace {

using amflow::wbmpc::Options;

struct BadCase {
  const char* pattern;
  std::function<void(Options&)> mutate;
};

TEST(WbmpcOptions, DefaultsAreValid) {
  std::string why;
  EXPECT_TRUE(Options{}.is_valid(&why)) << why;
  EXPECT_TRUE(Options::with_default_bounds().is_valid(&why)) << why;
}

TEST(WbmpcOptions, RejectsBadFieldsNamingThem) {
  const std::vector<BadCase> cases = {
      {"^horizon = 0 must be > 0", [](Options& o) { o.horizon = 0; }},
      {"^horizon = -3", [](Options& o) { o.horizon = -3; }},
      {"^dt = .* must be > 0", [](Options& o) { o.dt = 0.0; }},
      {"^dt = -0\\.01", [](Options& o) { o.dt = -0.01; }},
      {"^model\\.mass", [](Options& o) { o.model.mass = 0.0; }},
      {"^model\\.inertia\\[2\\]", [](Options& o) { o.model.inertia.z() = -1.0; }},
      {"^model\\.k_q", [](Options& o) { o.model.k_q = -1.0; }},
      {"^stage\\.ee_position\\[1\\] = -1 must be", [](Options& o) { o.stage.ee_position.y() = -1; }},
      {"^terminal\\.joints\\[3\\]", [](Options& o) { o.terminal.joints(3) = -0.5; }},
      {"^stage\\.attitude\\[0\\]", [](Options& o) { o.stage.attitude(0) = NAN; }},
      {"^control_weight\\[4\\]", [](Options& o) { o.control_weight(4) = -2.0; }},
      {"^control_rate_weight\\[9\\]", [](Options& o) { o.control_rate_weight(9) = -2.0; }},
      {"^x_lower\\[7\\] = 1 > x_upper\\[7\\] = -1",
       [](Options& o) {
         o.x_lower(7) = 1.0;
         o.x_upper(7) = -1.0;
       }},
      {"^u_lower\\[0\\] = 5 > u_upper\\[0\\] = 4",
       [](Options& o) {
         o.u_lower(0) = 5.0;
         o.u_upper(0) = 4.0;
       }},
      {"^qp\\.max_iterations", [](Options& o) { o.qp.max_iterations = 0; }},
  };
  for (const BadCase& c : cases) {
    Options o = Options::with_default_bounds();
    c.mutate(o);
    std::string why;
    EXPECT_FALSE(o.is_valid(&why)) << c.pattern;
    EXPECT_TRUE(std::regex_search(why, std::regex(c.pattern))) << "got: " << why;
    EXPECT_FALSE(o.is_valid(nullptr));
  }
}

TEST(WbmpcOptions, ConstructorThrowsWithTheFieldName) {
  Options o;
  o.dt = -1.0;
  try {
    amflow::wbmpc::WholeBodyMpc mpc(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("wbmpc::Options: dt = "))) << e.what();
  }
}

}  // namespace
