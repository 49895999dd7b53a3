// Statistics against closed forms and published tables, and `amflow compare`
// end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "amflow/framework/compare.hpp"
#include "amflow/framework/stats.hpp"
#include "test_support.hpp"

using namespace amflow;

TEST(Stats, IncompleteBetaMatchesBinomialSum) {
  // I_x(a, n - a + 1) = P(Binomial(n, x) >= a): for a = 2, b = 3, n = 4.
  for (double x : {0.1, 0.5, 0.8}) {
    const double exact = 6 * x * x * (1 - x) * (1 - x) + 4 * x * x * x * (1 - x) + x * x * x * x;
    EXPECT_NEAR(stats::incomplete_beta(2, 3, x), exact, 1e-13) << x;
  }
}

TEST(Stats, StudentTCdfMatchesClosedFormsForOneAndTwoDof) {
  for (double t : {-3.0, -0.4, 0.0, 1.3, 6.0}) {
    EXPECT_NEAR(stats::student_t_cdf(t, 1), 0.5 + std::atan(t) / M_PI, 1e-12);
    EXPECT_NEAR(stats::student_t_cdf(t, 2), 0.5 + t / (2 * std::sqrt(2 + t * t)), 1e-12);
  }
}

TEST(Stats, StudentTQuantilesMatchPublishedTable) {
  // Two-sided 95% critical values (any statistics textbook's t table).
  EXPECT_NEAR(stats::student_t_quantile(0.975, 1), 12.706, 5e-4);
  EXPECT_NEAR(stats::student_t_quantile(0.975, 4), 2.776, 5e-4);
  EXPECT_NEAR(stats::student_t_quantile(0.975, 10), 2.228, 5e-4);
  EXPECT_NEAR(stats::student_t_quantile(0.975, 30), 2.042, 5e-4);
  EXPECT_NEAR(stats::student_t_quantile(0.975, 1e6), 1.95996, 1e-4);
  EXPECT_NEAR(stats::student_t_quantile(0.5, 7), 0.0, 1e-10);
}

TEST(Stats, SummaryAndPairedTest) {
  const auto s = stats::summarize({2, 4, 4, 4, 5, 5, 7, 9, NAN});
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.std, std::sqrt(32.0 / 7.0), 1e-12);
  EXPECT_NEAR(s.ci_high - s.mean, 2.365 * s.std / std::sqrt(8.0), 1e-3);  // t(0.975, 7) = 2.365
  // Differences 1, .5, 1.5, .5, 1.5: mean 1, sd 0.5, t = sqrt(20); for 4 dof
  // P(|T| > t) = 1 - t (t^2 + 6) / (t^2 + 4)^1.5 (closed form of the 4-dof t).
  const auto p = stats::paired_t_test({1, 2, 3, 4, 5}, {2, 2.5, 4.5, 4.5, 6.5});
  EXPECT_NEAR(p.diff.mean, 1.0, 1e-12);
  EXPECT_NEAR(p.t, std::sqrt(20.0), 1e-12);
  const double t = std::sqrt(20.0);
  EXPECT_NEAR(p.p_value, 1 - t * (t * t + 6) / std::pow(t * t + 4, 1.5), 1e-10);
  double lo, hi;
  stats::wilson_interval(8, 10, &lo, &hi);
  EXPECT_NEAR(lo, 0.4902, 1e-4);
  EXPECT_NEAR(hi, 0.9433, 1e-4);
}

TEST(Compare, AdhocVariantSyntax) {
  const auto v = parse_adhoc_variant("ik:nodes.c.type=ik_controller,nodes.c.params.w=[1,2]");
  EXPECT_EQ(v.name, "ik");
  ASSERT_EQ(v.sets.size(), 2u);
  EXPECT_EQ(v.sets[1], "nodes.c.params.w=[1,2]");
  EXPECT_THROW(parse_adhoc_variant("no-colon"), ConfigurationError);
}

TEST(Compare, RunsPairedSeedsInParallelAndFindsTheBetterVariant) {
  const auto out = test::temp_dir("cmp");
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.sets = {"clock.duration=4", "nodes.reference.params.noise_std=0.05"};
  o.adhoc = {"gentle:nodes.pid.params.kp=10,nodes.pid.params.kd=3"};
  o.only = {"stiff"};
  o.seeds = 4;
  o.jobs = 2;
  o.out_root = out;
  o.exe = AMFLOW_EXE;
  o.progress = false;
  std::filesystem::path folder;
  ASSERT_EQ(run_compare(o, &folder), 0);
  std::ifstream f(folder / "compare.json");
  const auto j = nlohmann::json::parse(f);
  ASSERT_EQ(j["variants"].size(), 2u);
  EXPECT_EQ(j["variants"][0]["name"], "stiff");
  EXPECT_EQ(j["variants"][1]["name"], "gentle");
  const auto& stiff = j["variants"][0]["metrics"]["rms_error"];
  const auto& gentle = j["variants"][1]["metrics"]["rms_error"];
  EXPECT_LT(stiff["mean"].get<double>(), gentle["mean"].get<double>());
  EXPECT_LT(j["paired"][0]["metrics"]["rms_error"]["p_value"].get<double>(), 0.05);
  // Pairing: the compare's seed-3 run of 'stiff' is the plain run with --seed 3.
  auto single = test::load_file(o.pipeline, LoadOptions{{o.sets[0], o.sets[1]}, "stiff", 3});
  const auto r = single->run();
  EXPECT_DOUBLE_EQ(stiff["values"][2].get<double>(), r.metrics.at("rms_error"));
  EXPECT_TRUE(std::filesystem::exists(folder / "compare.md"));
}

TEST(Compare, NeedsTwoVariants) {
  const std::string msg = test::config_error_of([] {
    CompareOptions o;
    o.pipeline = std::string(AMFLOW_TEST_PIPELINE_DIR) + "/valid-minimal.yaml";
    o.exe = AMFLOW_EXE;
    run_compare(o, nullptr);
  });
  EXPECT_NE(msg.find("a comparison needs at least two variants"), std::string::npos) << msg;
}
