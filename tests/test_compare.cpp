// Statistics against closed forms, published tables and hand computation
// (SciPy in tests/scripts/test_stats_scipy.py), and `amflow compare` end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <csignal>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "amflow/framework/compare.hpp"
#include "amflow/framework/stats.hpp"
#include "test_support.hpp"

using namespace amflow;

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

TEST(Stats, ExactMcNemarIsTheBinomialTestOfTheDiscordantPairs) {
  // b = 1, c = 6: P(X <= 1) = (1 + 7) / 2^7, doubled.
  EXPECT_NEAR(stats::mcnemar_exact_p(1, 6), 16.0 / 128.0, 1e-15);
  EXPECT_NEAR(stats::mcnemar_exact_p(6, 1), 16.0 / 128.0, 1e-15);
  EXPECT_DOUBLE_EQ(stats::mcnemar_exact_p(3, 3), 1.0);  // 2 * 42/64 capped at 1
  EXPECT_DOUBLE_EQ(stats::mcnemar_exact_p(0, 0), 1.0);
  EXPECT_NEAR(stats::mcnemar_exact_p(0, 10), 2.0 / 1024.0, 1e-15);
  // Per-seed successes: concordant seeds do not count.
  const std::vector<double> a = {1, 1, 0, 1, 0, 0, 0, 0, 1, 0, NAN};
  const std::vector<double> b = {1, 0, 1, 1, 1, 1, 1, 1, 0, 0, 1};
  const auto m = stats::mcnemar_exact(a, b);
  EXPECT_EQ(m.n, 10u);
  EXPECT_EQ(m.b, 2u);
  EXPECT_EQ(m.c, 5u);
  EXPECT_DOUBLE_EQ(m.p_value, stats::mcnemar_exact_p(2, 5));
  EXPECT_NEAR(m.p_value, 2.0 * (1 + 7 + 21) / 128.0, 1e-15);
}

TEST(Stats, WilcoxonExactAndNormalApproximation) {
  // Exact: all 5 differences positive, W+ = 15, P = 1/32 each side.
  auto w = stats::wilcoxon_signed_rank({0, 0, 0, 0, 0}, {1, 2, 3, 4, 5});
  EXPECT_TRUE(w.exact);
  EXPECT_DOUBLE_EQ(w.statistic, 0);
  EXPECT_NEAR(w.p_value, 2.0 / 32.0, 1e-15);
  // One negative (rank 1): W- = 1; P(W+ >= 14) = P(W+ <= 1) = 2/32.
  w = stats::wilcoxon_signed_rank({0, 0, 0, 0, 0}, {-1, 2, 3, 4, 5});
  EXPECT_DOUBLE_EQ(w.w_minus, 1);
  EXPECT_NEAR(w.p_value, 4.0 / 32.0, 1e-15);
  // Ties and a zero: differences 1, 1, -1, 2, 0 -> zero dropped, ranks 2, 2,
  // 2, 4; W+ = 8, W- = 2, mean 5, variance (4*5*9 - (27 - 3)/2) / 24 = 7,
  // z = (2 - 5 + 0.5) / sqrt(7).
  w = stats::wilcoxon_signed_rank({0, 0, 0, 0, 0}, {1, 1, -1, 2, 0});
  EXPECT_FALSE(w.exact);
  EXPECT_EQ(w.zeros, 1u);
  EXPECT_DOUBLE_EQ(w.w_plus, 8);
  EXPECT_DOUBLE_EQ(w.w_minus, 2);
  EXPECT_NEAR(w.z, -2.5 / std::sqrt(7.0), 1e-12);
  EXPECT_NEAR(w.p_value, std::erfc(2.5 / std::sqrt(7.0) / std::sqrt(2.0)), 1e-12);
}

TEST(Stats, HolmOnATextbookExample) {
  // Holm (1979): sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 ->
  // 0.02, 0.03, 0.06, 0.04 -> monotone 0.02, 0.03, 0.06, 0.06.
  const auto h = stats::holm_adjust({0.01, 0.04, 0.03, NAN, 0.005});
  ASSERT_EQ(h.size(), 5u);
  EXPECT_NEAR(h[0], 0.03, 1e-15);
  EXPECT_NEAR(h[1], 0.06, 1e-15);
  EXPECT_NEAR(h[2], 0.06, 1e-15);
  EXPECT_TRUE(std::isnan(h[3]));  // no test: not in the family
  EXPECT_NEAR(h[4], 0.02, 1e-15);
  EXPECT_DOUBLE_EQ(stats::holm_adjust({0.5, 0.9})[1], 1.0);  // capped
}

TEST(Stats, BootstrapIsSeededAndCoversTheMean) {
  std::vector<double> d;
  for (int i = 0; i < 50; ++i) d.push_back(i);
  const auto ci = stats::bootstrap_mean_ci(d);
  const auto again = stats::bootstrap_mean_ci(d);
  EXPECT_EQ(ci.low, again.low);
  EXPECT_EQ(ci.high, again.high);
  // Close to mean ± 1.96 se: se = sqrt((50^2 - 1) / 12 / 50) = 2.04 (plug-in sd).
  EXPECT_NEAR(ci.low, 24.5 - 1.96 * 2.04, 0.4);
  EXPECT_NEAR(ci.high, 24.5 + 1.96 * 2.04, 0.4);
  const auto other = stats::bootstrap_mean_ci(d, 1);
  EXPECT_NE(ci.low, other.low);
  const auto flat = stats::bootstrap_mean_ci({0.5, 0.5, 0.5});
  EXPECT_DOUBLE_EQ(flat.low, 0.5);
  EXPECT_DOUBLE_EQ(flat.high, 0.5);
}

TEST(Stats, SeedsForEightyPercentPower) {
  // G*Power's paired t-test (two-sided alpha 0.05, power 0.8): dz = 0.5 ->
  // 34 pairs, dz = 0.8 -> 15 pairs, dz = 0.3 -> 90 pairs.
  EXPECT_EQ(stats::seeds_for_power_paired_t(0.5, 1.0), 34);
  EXPECT_EQ(stats::seeds_for_power_paired_t(-0.8, 1.0), 15);
  EXPECT_EQ(stats::seeds_for_power_paired_t(0.3, 1.0), 90);
  EXPECT_TRUE(std::isnan(stats::seeds_for_power_paired_t(0.0, 1.0)));
  // Connor (1987) by hand: p10 = 0.1, p01 = 0.3: psi = 0.4, delta = 0.2,
  // (1.95996 * sqrt(0.4) + 0.84162 * sqrt(0.36))^2 / 0.04 = 76.09 -> 77.
  EXPECT_EQ(stats::seeds_for_power_mcnemar(0.1, 0.3), 77);
  EXPECT_TRUE(std::isnan(stats::seeds_for_power_mcnemar(0.2, 0.2)));
}

TEST(Stats, ConstantDifferenceHasNoTest) {
  const auto t = stats::paired_t_test({1, 2, 3}, {1.5, 2.5, 3.5});
  EXPECT_TRUE(std::isnan(t.p_value));
  EXPECT_TRUE(stats::is_constant(stats::paired_differences({1, 2, 3}, {1.5, 2.5, 3.5})));
  EXPECT_FALSE(stats::is_constant({0.5, 0.5000001}));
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

namespace {

nlohmann::json compare_json(const std::filesystem::path& folder) {
  std::ifstream f(folder / "compare.json");
  return nlohmann::json::parse(f);
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(Compare, SeedIndependentDifferencesGetNoTestAndNoStar) {
  // pid_mass without noise does not depend on the seed: soft and stiff differ
  // by the same amount on every seed, and a copy of soft is identical to it.
  const auto out = test::temp_dir("cmp");
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.sets = {"clock.duration=3"};  // the metrics start at 2 s
  o.only = {"soft", "stiff"};
  o.adhoc = {"soft_again:nodes.pid.params.kp=15.0,nodes.pid.params.kd=4.0"};
  o.seeds = 3;
  o.jobs = 2;
  o.out_root = out;
  o.exe = AMFLOW_EXE;
  o.progress = false;
  std::filesystem::path folder;
  ASSERT_EQ(run_compare(o, &folder), 0);
  const auto j = compare_json(folder);
  const auto& stiff = j["paired"][0]["metrics"]["rms_error"];
  EXPECT_EQ(stiff["test"], "none");
  EXPECT_TRUE(stiff["p_value"].is_null());
  EXPECT_FALSE(stiff["significant"].get<bool>());
  EXPECT_NE(stiff["no_test"].get<std::string>().find("on every seed: no randomness to test"),
            std::string::npos);
  const auto& same = j["paired"][1]["metrics"]["rms_error"];
  EXPECT_EQ(same["no_test"], "identical on every seed");
  EXPECT_TRUE(same["p_value"].is_null());
  for (const auto& pair : j["paired"])
    for (const auto& [k, m] : pair["metrics"].items()) EXPECT_FALSE(m["significant"].get<bool>()) << k;
  const std::string md = read_text(folder / "compare.md");
  EXPECT_NE(md.find("no randomness to test"), std::string::npos) << md;
  EXPECT_NE(md.find("identical on every seed"), std::string::npos) << md;
  EXPECT_EQ(md.find(" * |"), std::string::npos) << md;
}

TEST(Compare, FailedRunsCountAsFailuresAndAreListed) {
  // A stand-in for `amflow run` with set outcomes: soft seed 7 writes no
  // metrics.json, stiff seed 8 crashes; the rest write success and error.
  const auto out = test::temp_dir("cmp");
  const auto table = out / "runs.txt";
  std::ofstream(table) << "soft 1 0 {\"success\":1,\"error\":1.0}\n"
                          "soft 2 0 {\"success\":1,\"error\":1.2}\n"
                          "soft 3 0 {\"success\":1,\"error\":0.9}\n"
                          "soft 4 0 {\"success\":1,\"error\":1.1}\n"
                          "soft 5 0 {\"success\":1,\"error\":1.3}\n"
                          "soft 6 0 {\"success\":1,\"error\":1.0}\n"
                          "soft 7 0 -\n"
                          "soft 8 0 {\"success\":1,\"error\":1.05}\n"
                          "stiff 1 0 {\"success\":0,\"error\":0.8}\n"
                          "stiff 2 0 {\"success\":0,\"error\":1.0}\n"
                          "stiff 3 0 {\"success\":1,\"error\":0.85}\n"
                          "stiff 4 0 {\"success\":0,\"error\":0.7}\n"
                          "stiff 5 0 {\"success\":0,\"error\":1.0}\n"
                          "stiff 6 0 {\"success\":1,\"error\":0.95}\n"
                          "stiff 7 0 {\"success\":1,\"error\":0.9}\n"
                          "stiff 8 segv -\n";
  ::setenv("AMFLOW_FAKE_TABLE", table.c_str(), 1);
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.only = {"soft", "stiff"};
  o.seeds = 8;
  o.first_seed = 1;
  o.jobs = 2;
  o.out_root = out;
  o.exe = AMFLOW_FAKE_RUN;
  o.progress = false;
  std::filesystem::path folder;
  EXPECT_EQ(run_compare(o, &folder), 1);
  ::unsetenv("AMFLOW_FAKE_TABLE");
  const auto j = compare_json(folder);
  const auto& soft = j["variants"][0]["metrics"]["success"];
  const auto& stiff = j["variants"][1]["metrics"]["success"];
  EXPECT_EQ(soft["rate"]["k"], 7);
  EXPECT_EQ(soft["rate"]["n"], 8);  // the run without metrics.json is a failure, not dropped
  EXPECT_EQ(stiff["rate"]["k"], 3);
  EXPECT_EQ(stiff["rate"]["n"], 8);
  EXPECT_EQ(soft["values"][6], 0.0);
  EXPECT_EQ(stiff["values"][7], 0.0);
  // McNemar on the per-seed successes: seeds 1, 2, 4, 5, 8 soft only; 7
  // stiff only -> the exact binomial test of 5 against 1.
  const auto& s = j["paired"][0]["metrics"]["success"];
  EXPECT_EQ(s["test"], "mcnemar_exact");
  EXPECT_EQ(s["mcnemar"]["baseline_only"], 5);
  EXPECT_EQ(s["mcnemar"]["variant_only"], 1);
  EXPECT_DOUBLE_EQ(s["p_value"].get<double>(), stats::mcnemar_exact_p(5, 1));
  EXPECT_NEAR(s["p_value"].get<double>(), 14.0 / 64.0, 1e-15);
  EXPECT_EQ(s["n"], 8);
  // The continuous metric keeps only the seeds both runs measured.
  const auto& e = j["paired"][0]["metrics"]["error"];
  EXPECT_EQ(e["test"], "paired_t");
  EXPECT_EQ(e["n"], 6);
  EXPECT_TRUE(e["wilcoxon"]["p_value"].is_number());
  // Holm across the two tested metrics.
  const double p1 = s["p_value"], p2 = e["p_value"];
  EXPECT_NEAR(std::max(s["p_holm"].get<double>(), e["p_holm"].get<double>()),
              std::min(1.0, std::max(2 * std::min(p1, p2), std::max(p1, p2))), 1e-15);
  // The failed runs, by variant and seed, with their status and output.
  ASSERT_EQ(j["failed_runs"].size(), 2u);
  std::map<std::string, nlohmann::json> failed;
  for (const auto& f : j["failed_runs"]) failed[f["variant"].get<std::string>()] = f;
  EXPECT_EQ(failed["soft"]["seed"], 7);
  EXPECT_EQ(failed["soft"]["exit_status"], 0);
  EXPECT_FALSE(failed["soft"]["metrics_json"].get<bool>());
  EXPECT_EQ(failed["stiff"]["seed"], 8);
  EXPECT_EQ(failed["stiff"]["exit_status"], 128 + SIGSEGV);
  EXPECT_EQ(failed["stiff"]["output_tail"].back(), "fake run: about to crash");
  const std::string md = read_text(folder / "compare.md");
  EXPECT_NE(md.find("## Failed runs"), std::string::npos) << md;
  EXPECT_NE(md.find("`stiff` seed 8: exit status 139, no metrics.json"), std::string::npos) << md;
  EXPECT_NE(md.find("`soft` seed 7: exit status 0, no metrics.json"), std::string::npos) << md;
  EXPECT_NE(md.find("exact McNemar, 5 vs 1 discordant"), std::string::npos) << md;
}
