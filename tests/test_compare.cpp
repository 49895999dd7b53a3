// Statistics against closed forms, published tables and hand computation
// (SciPy in tests/scripts/test_stats_scipy.py), and `amflow compare` end to end.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "amflow/framework/compare.hpp"
#include "amflow/framework/stats.hpp"
#include "compare_test_util.hpp"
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
  o.exec.jobs = 2;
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

using test::compare_json;
using test::read_text;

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
  o.exec.jobs = 2;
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
    for (const auto& [k, m] : pair["metrics"].items())
      EXPECT_FALSE(m["significant"].get<bool>()) << k;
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
  o.exec.jobs = 2;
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

TEST(Compare, GridIsTheProductOfItsAxesNamedByShortestSuffixes) {
  const auto g = grid_variants({"nodes.pid.params.kp=10,20", "nodes.pid.params.kd=[1,2],3"});
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].name, "kp=10+kd=_1_2_");  // a folder name: [ ] , become _
  EXPECT_EQ(g[1].name, "kp=10+kd=3");
  EXPECT_EQ(g[3].name, "kp=20+kd=3");
  EXPECT_EQ(g[2].sets,
            (std::vector<std::string>{"nodes.pid.params.kp=20", "nodes.pid.params.kd=[1,2]"}));
  // Two axes ending alike are told apart by a longer suffix.
  const auto h = grid_variants({"nodes.a.params.gain=1", "nodes.b.params.gain=2,3"});
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[1].name, "a.params.gain=1+b.params.gain=3");
  EXPECT_THROW(grid_variants({"nodes.pid.params.kp"}), ConfigurationError);
  EXPECT_THROW(grid_variants({"nodes.pid.params.kp=1,1"}), ConfigurationError);
  EXPECT_THROW(grid_variants({"k=1", "k=2"}), ConfigurationError);
}

namespace {

CompareOptions pid_options(const std::filesystem::path& out) {
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.sets = {"clock.duration=3", "nodes.reference.params.noise_std=0.05"};
  o.only = {"soft", "stiff"};
  o.seeds = 6;
  o.first_seed = 1;
  o.exec.jobs = 2;
  o.out_root = out;
  o.exe = AMFLOW_EXE;
  o.progress = false;
  return o;
}

/// The arguments of `amflow compare` for pid_options().
std::vector<std::string> pid_cli(const std::filesystem::path& dir) {
  return {AMFLOW_EXE,
          "compare",
          std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml",
          "--set",
          "clock.duration=3",
          "--set",
          "nodes.reference.params.noise_std=0.05",
          "--variants",
          "soft,stiff",
          "--seeds",
          "6",
          "--seed",
          "1",
          "-j",
          "1",
          "--no-plots",
          "--dir",
          dir.string()};
}

pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& output) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

std::size_t count_status_files(const std::filesystem::path& dir) {
  std::size_t n = 0;
  if (!std::filesystem::exists(dir)) return 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    n += e.path().filename() == "status.json";
  return n;
}

/// Processes whose command line mentions `needle`.
int processes_mentioning(const std::string& needle) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    std::ifstream f(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (cmd.find(needle) != std::string::npos) ++n;
  }
  return n;
}

}  // namespace

TEST(Compare, KilledHalfwayAndResumedEndsLikeOneRunStraightThrough) {
  const auto out = test::temp_dir("cmp");
  // Straight through.
  auto o = pid_options(out);
  o.dir = out / "straight";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  // Killed (SIGKILL: no chance to clean up) once a third of the runs ended.
  const auto dir = out / "killed";
  const pid_t pid = spawn(pid_cli(dir), out / "killed.txt");
  ASSERT_GT(pid, 0);
  for (int i = 0; i < 600 && count_status_files(dir) < 4; ++i) usleep(20000);
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  const std::size_t ended = count_status_files(dir);
  ASSERT_GE(ended, 4u);
  ASSERT_LT(ended, 12u) << "the comparison finished before it was killed";
  EXPECT_FALSE(std::filesystem::exists(dir / "compare.json"));
  // Its runs died with it (none left writing into the folder).
  usleep(200000);
  EXPECT_EQ(processes_mentioning(dir.string() + "/"), 0);
  // A partial summary runs nothing: the seeds whose runs both ended.
  CompareOptions partial;
  partial.pipeline = dir;
  partial.summary_only = true;
  partial.exe = AMFLOW_EXE;
  partial.progress = false;
  run_compare(partial, nullptr);
  const auto pj = compare_json(dir);
  EXPECT_EQ(pj["partial_of_seeds"], 6);
  EXPECT_GE(pj["seeds"].size(), 1u);
  EXPECT_LE(pj["seeds"].size() * 2, ended);
  EXPECT_EQ(pj["variants"][0]["metrics"]["rms_error"]["values"].size(), pj["seeds"].size());
  EXPECT_EQ(count_status_files(dir), ended);  // nothing ran
  EXPECT_NE(read_text(dir / "compare.md").find("**Partial**"), std::string::npos);
  // Resumed by naming the folder: only what was missing runs.
  CompareOptions r;
  r.pipeline = dir;
  r.exe = AMFLOW_EXE;
  r.exec.jobs = 2;
  r.progress = false;
  ASSERT_EQ(run_compare(r, nullptr), 0);
  EXPECT_EQ(count_status_files(dir), 12u);
  EXPECT_EQ(read_text(dir / "compare.json"), read_text(o.dir / "compare.json"));
  EXPECT_EQ(read_text(dir / "compare.md"), read_text(o.dir / "compare.md"));
  // A finished comparison resumed runs nothing and writes the same summary.
  ASSERT_EQ(run_compare(r, nullptr), 0);
  EXPECT_EQ(read_text(dir / "compare.json"), read_text(o.dir / "compare.json"));
}

TEST(Compare, GrowsBySeedsAndRerunsFailuresOnRequest) {
  const auto out = test::temp_dir("cmp");
  const auto table = out / "runs.txt", log = out / "log.txt";
  const auto write_table = [&](const char* soft3) {
    std::ofstream t(table);
    for (int s = 1; s <= 6; ++s) {
      t << "soft " << s << " "
        << (s == 3 ? soft3 : "0 {\"success\":1,\"error\":1.0" + std::to_string(s) + "}") << "\n";
      t << "stiff " << s << " 0 {\"success\":" << (s % 2) << ",\"error\":0.9" << s << "}\n";
    }
  };
  write_table("1 -");
  ::setenv("AMFLOW_FAKE_TABLE", table.c_str(), 1);
  ::setenv("AMFLOW_FAKE_LOG", log.c_str(), 1);
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.only = {"soft", "stiff"};
  o.seeds = 4;
  o.first_seed = 1;
  o.dir = out / "c";
  o.exe = AMFLOW_FAKE_RUN;
  o.progress = false;
  EXPECT_EQ(run_compare(o, nullptr), 1);  // soft seed 3 failed
  EXPECT_EQ(compare_json(o.dir)["failed_runs"].size(), 1u);
  // Grow to 6 seeds: only seeds 5 and 6 run; the failure is kept.
  std::filesystem::remove(log);
  CompareOptions g;
  g.pipeline = o.dir;
  g.seeds = 6;
  g.exe = AMFLOW_FAKE_RUN;
  g.progress = false;
  EXPECT_EQ(run_compare(g, nullptr), 1);
  EXPECT_EQ(read_text(log), "soft 5\nstiff 5\nsoft 6\nstiff 6\n");
  auto j = compare_json(o.dir);
  EXPECT_EQ(j["seeds"].size(), 6u);
  EXPECT_EQ(j["variants"][0]["metrics"]["success"]["rate"]["n"], 6);
  EXPECT_EQ(j["failed_runs"][0]["seed"], 3);
  // The failure was transient: --rerun-failed runs it, and only it, again.
  write_table("0 {\"success\":1,\"error\":1.03}");
  std::filesystem::remove(log);
  g.seeds.reset();
  g.rerun_failed = true;
  EXPECT_EQ(run_compare(g, nullptr), 0);
  EXPECT_EQ(read_text(log), "soft 3\n");
  j = compare_json(o.dir);
  EXPECT_TRUE(j["failed_runs"].empty());
  EXPECT_EQ(j["variants"][0]["metrics"]["success"]["rate"]["k"], 6);
  ::unsetenv("AMFLOW_FAKE_TABLE");
  ::unsetenv("AMFLOW_FAKE_LOG");
}

TEST(Compare, AFolderOfAnotherComparisonOrBuildIsRefusedAndNothingMerged) {
  const auto out = test::temp_dir("cmp");
  auto o = pid_options(out);
  o.seeds = 2;
  o.dir = out / "c";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  const std::string before = read_text(o.dir / "compare.json");
  const auto error_of = [](CompareOptions x) {
    return test::config_error_of([&] { run_compare(x, nullptr); });
  };
  // Other variants, other overrides, another pipeline, into the same folder.
  auto v = o;
  v.only = {"soft"};
  v.adhoc = {"gentle:nodes.pid.params.kp=10"};
  EXPECT_NE(error_of(v).find("the folder compares soft, stiff"), std::string::npos) << error_of(v);
  auto s = o;
  s.sets = {"clock.duration=4"};
  EXPECT_NE(error_of(s).find("with --set clock.duration=3"), std::string::npos) << error_of(s);
  auto p = o;
  p.pipeline = std::string(AMFLOW_TEST_PIPELINE_DIR) + "/valid-minimal.yaml";
  EXPECT_NE(error_of(p).find("the folder compares"), std::string::npos) << error_of(p);
  // Fewer seeds, a moved first seed, variants given with a folder.
  CompareOptions r;
  r.pipeline = o.dir;
  r.exe = AMFLOW_EXE;
  r.progress = false;
  auto fewer = r;
  fewer.seeds = 1;
  EXPECT_NE(error_of(fewer).find("would drop runs"), std::string::npos) << error_of(fewer);
  auto moved = r;
  moved.first_seed = 5;
  EXPECT_NE(error_of(moved).find("its seeds can grow"), std::string::npos) << error_of(moved);
  auto extra = r;
  extra.grid = {"nodes.pid.params.kp=1,2"};
  EXPECT_NE(error_of(extra).find("fixes the variants"), std::string::npos) << error_of(extra);
  // Another amflow build.
  auto plan = nlohmann::json::parse(read_text(o.dir / "plan.json"));
  plan["amflow"]["version"] = "0.0.1";
  std::ofstream(o.dir / "plan.json") << plan.dump(2);
  const std::string other = error_of(r);
  EXPECT_NE(other.find("the comparison was started by amflow 0.0.1"), std::string::npos) << other;
  EXPECT_NE(other.find("--allow-other-build"), std::string::npos) << other;
  // Not a comparison folder at all.
  CompareOptions none = r;
  none.pipeline = out;
  EXPECT_NE(error_of(none).find("not a comparison folder"), std::string::npos) << error_of(none);
  EXPECT_EQ(read_text(o.dir / "compare.json"), before);  // nothing was merged
}

TEST(Compare, AGridKeyThatDoesNotExistIsNamedAsTheGridGaveIt) {
  const auto out = test::temp_dir("cmp");
  auto o = pid_options(out);
  o.only.clear();
  o.grid = {"nodes.pid.params.kpp=10,20"};
  const std::string msg = test::config_error_of([&] { run_compare(o, nullptr); });
  EXPECT_NE(msg.find("--grid nodes.pid.params.kpp=10,20"), std::string::npos) << msg;
  EXPECT_NE(msg.find("kpp"), std::string::npos) << msg;
  EXPECT_FALSE(std::filesystem::exists(out / "pid_mass"));  // nothing ran, no folder
}

TEST(Compare, AGridRunsEveryPointOnTheSameSeeds) {
  const auto out = test::temp_dir("cmp");
  auto o = pid_options(out);
  o.only.clear();
  o.grid = {"nodes.pid.params.kp=15,150", "nodes.pid.params.kd=4,25"};
  o.seeds = 2;
  o.dir = out / "g";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  const auto j = compare_json(o.dir);
  ASSERT_EQ(j["variants"].size(), 4u);
  EXPECT_EQ(j["variants"][0]["name"], "kp=15+kd=4");
  EXPECT_EQ(j["variants"][3]["name"], "kp=150+kd=25");
  // The grid point kp=150, kd=25 is the pipeline's 'stiff': the same numbers.
  auto s = pid_options(out);
  s.seeds = 2;
  s.dir = out / "s";
  ASSERT_EQ(run_compare(s, nullptr), 0);
  EXPECT_EQ(j["variants"][3]["metrics"]["rms_error"]["values"],
            compare_json(s.dir)["variants"][1]["metrics"]["rms_error"]["values"]);
}

TEST(Compare, ARunOverItsTimeLimitIsAListedFailure) {
  const auto out = test::temp_dir("cmp");
  const auto table = out / "runs.txt";
  std::ofstream(table) << "soft 1 0 {\"success\":1}\nstiff 1 0 {\"success\":1}\n"
                          "soft 2 0 {\"success\":1}\nstiff 2 hang {\"success\":1}\n";
  ::setenv("AMFLOW_FAKE_TABLE", table.c_str(), 1);
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.only = {"soft", "stiff"};
  o.seeds = 2;
  o.first_seed = 1;
  o.exec.jobs = 2;
  o.exec.timeout_s = 1.0;
  o.dir = out / "c";
  o.exe = AMFLOW_FAKE_RUN;
  o.progress = false;
  EXPECT_EQ(run_compare(o, nullptr), 1);  // returns: the 60 s hang was killed (below)
  ::unsetenv("AMFLOW_FAKE_TABLE");
  const auto j = compare_json(o.dir);
  ASSERT_EQ(j["failed_runs"].size(), 1u);
  EXPECT_EQ(j["failed_runs"][0]["seed"], 2);
  EXPECT_TRUE(j["failed_runs"][0]["timed_out"].get<bool>());
  EXPECT_EQ(j["failed_runs"][0]["exit_status"], 128 + SIGTERM);
  EXPECT_EQ(j["variants"][1]["metrics"]["success"]["rate"]["k"], 1);  // counted as a failure
  EXPECT_NE(read_text(o.dir / "compare.md").find("`stiff` seed 2: timed out"), std::string::npos);
}

TEST(Compare, APipelineThatChangedSinceTheStartIsRefused) {
  const auto out = test::temp_dir("cmp");
  const auto copy = out / "pid_mass.yaml";
  std::filesystem::copy_file(std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml",
                             copy);
  std::ofstream(out / "plugins.txt");  // (the copy finds its plugins on the default path)
  auto o = pid_options(out);
  o.pipeline = copy;
  o.seeds = 1;
  o.dir = out / "c";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  std::string text = read_text(copy);
  const auto at = text.find("damping: 0.5");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "damping: 0.6");
  std::ofstream(copy) << text;
  CompareOptions r;
  r.pipeline = o.dir;
  r.seeds = 2;
  r.exe = AMFLOW_EXE;
  r.progress = false;
  const std::string msg = test::config_error_of([&] { run_compare(r, nullptr); });
  EXPECT_NE(msg.find("variant 'soft' of " + copy.string() + " resolves differently"),
            std::string::npos)
      << msg;
  EXPECT_EQ(nlohmann::json::parse(read_text(o.dir / "plan.json"))["seeds"], 1);  // not grown
}

TEST(Compare, SlurmWithoutSbatchOnThePathIsAClearError) {
  const auto out = test::temp_dir("cmp");
  auto o = pid_options(out);
  o.seeds = 1;
  o.dir = out / "c";
  o.exec.kind = ExecutorOptions::Kind::kSlurm;
  const std::string path = std::getenv("PATH");
  ::setenv("PATH", "/nonexistent", 1);
  const std::string msg = test::config_error_of([&] { run_compare(o, nullptr); });
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_NE(msg.find("no sbatch on the PATH (/nonexistent)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--executor local"), std::string::npos) << msg;
}

TEST(Compare, TwoComparisonsOnOneFolderAreRefused) {
  const auto out = test::temp_dir("cmp");
  auto o = pid_options(out);
  o.seeds = 1;
  o.dir = out / "c";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  // Another amflow compare holds the folder's lock.
  const int fd = ::open((o.dir / ".lock").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  CompareOptions r;
  r.pipeline = o.dir;
  r.seeds = 2;
  r.exe = AMFLOW_EXE;
  r.progress = false;
  const std::string msg = test::config_error_of([&] { run_compare(r, nullptr); });
  ::close(fd);
  EXPECT_NE(msg.find("another amflow compare is running on this folder"), std::string::npos) << msg;
  EXPECT_EQ(nlohmann::json::parse(read_text(o.dir / "plan.json"))["seeds"], 1);  // untouched
}

TEST(Compare, MetricsNamesTheTestedFamilyAndATypoKeepsTheRuns) {
  const auto out = test::temp_dir("cmp");
  const auto table = out / "runs.txt";
  {
    std::ofstream t(table);
    for (int s = 1; s <= 8; ++s) {
      t << "soft " << s << " 0 {\"success\":" << (s <= 7) << ",\"error\":1.0" << s
        << ",\"extra\":" << s << "}\n";
      t << "stiff " << s << " 0 {\"success\":" << (s <= 2) << ",\"error\":0.9" << (9 - s)
        << ",\"extra\":" << 2 * s << "}\n";
    }
  }
  ::setenv("AMFLOW_FAKE_TABLE", table.c_str(), 1);
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.only = {"soft", "stiff"};
  o.seeds = 8;
  o.first_seed = 1;
  o.exe = AMFLOW_FAKE_RUN;
  o.progress = false;
  o.dir = out / "c";
  o.metrics = {"sucess"};
  const std::string msg = test::config_error_of([&] { run_compare(o, nullptr); });
  EXPECT_NE(msg.find("no run wrote metric 'sucess'; did you mean 'success'? (the runs wrote: "
                     "error, extra, success)"),
            std::string::npos)
      << msg;
  EXPECT_EQ(count_status_files(o.dir), 16u);  // the runs are kept
  CompareOptions r;
  r.pipeline = o.dir;
  r.summary_only = true;
  r.metrics = {"success"};
  r.exe = AMFLOW_FAKE_RUN;
  r.progress = false;
  EXPECT_EQ(run_compare(r, nullptr), 0);
  ::unsetenv("AMFLOW_FAKE_TABLE");
  const auto j = compare_json(o.dir);
  EXPECT_FALSE(j.contains("partial_of_seeds"));  // every run had ended: the whole comparison
  ASSERT_EQ(j["paired"][0]["metrics"].size(), 1u);
  const auto& s = j["paired"][0]["metrics"]["success"];
  EXPECT_DOUBLE_EQ(s["p_holm"].get<double>(), s["p_value"].get<double>());  // a family of one
  EXPECT_DOUBLE_EQ(s["p_value"].get<double>(), stats::mcnemar_exact_p(5, 0));
  EXPECT_TRUE(j["variants"][0]["metrics"].contains("extra"));  // described, untested
  EXPECT_EQ(read_text(o.dir / "compare.md").find("| extra |"), std::string::npos);
}
