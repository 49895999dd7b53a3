// `amflow compare --executor slurm` against the real one-node cluster that
// the ctest fixture `slurm` starts (scripts/slurm_cluster.sh): the same
// comparison as the local executor, failures counted and listed.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "amflow/framework/compare.hpp"
#include "compare_test_util.hpp"
#include "test_support.hpp"

using namespace amflow;

namespace {

using test::compare_json;
using test::read_text;

/// The cluster answers, or the test is skipped (the fixture could not
/// start it: not root).
bool cluster_up() {
  return std::getenv("SLURM_CONF") && std::system("scontrol ping >/dev/null 2>&1") == 0;
}

}  // namespace

TEST(SlurmCompare, GivesTheSameComparisonAsTheLocalExecutor) {
  if (!cluster_up()) GTEST_SKIP() << "no Slurm cluster at $SLURM_CONF";
  const auto out = test::temp_dir("slurm");
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.sets = {"clock.duration=3", "nodes.reference.params.noise_std=0.05"};
  o.only = {"soft", "stiff"};
  o.seeds = 3;
  o.first_seed = 1;
  o.exe = AMFLOW_EXE;
  o.progress = false;
  o.exec.jobs = 2;
  o.dir = out / "local";
  ASSERT_EQ(run_compare(o, nullptr), 0);
  auto s = o;
  s.dir = out / "slurm";
  s.exec.kind = ExecutorOptions::Kind::kSlurm;
  s.exec.poll_s = 0.2;
  ASSERT_EQ(run_compare(s, nullptr), 0);
  const auto a = compare_json(o.dir), b = compare_json(s.dir);
  ASSERT_EQ(b["variants"].size(), 2u);
  for (std::size_t v = 0; v < 2; ++v)
    for (const auto& [k, m] : a["variants"][v]["metrics"].items()) {
      EXPECT_EQ(b["variants"][v]["metrics"][k]["values"], m["values"]) << k;
      EXPECT_EQ(m["values"].size(), 3u);
    }
  // Per-seed metrics identical, and so is everything compare.json says.
  EXPECT_EQ(a, b);
  EXPECT_EQ(read_text(o.dir / "compare.md"), read_text(s.dir / "compare.md"));
  // Each run says where it ran.
  const auto st = nlohmann::json::parse(read_text(s.dir / "soft" / "seed2" / "status.json"));
  EXPECT_EQ(st["executor"], "slurm");
  EXPECT_TRUE(st["slurm_job"].is_string());
  EXPECT_TRUE(std::filesystem::exists(s.dir / "slurm" / "array-0.sh"));
}

TEST(SlurmCompare, AFailingJobIsACountedListedFailure) {
  if (!cluster_up()) GTEST_SKIP() << "no Slurm cluster at $SLURM_CONF";
  const auto out = test::temp_dir("slurm");
  const auto table = out / "runs.txt";
  std::ofstream(table) << "soft 1 0 {\"success\":1}\nstiff 1 0 {\"success\":1}\n"
                          "soft 2 0 {\"success\":1}\nstiff 2 3 -\n"
                          "soft 3 0 {\"success\":1}\nstiff 3 killparent -\n"
                          "soft 4 segv -\nstiff 4 0 {\"success\":0}\n";
  ::setenv("AMFLOW_FAKE_TABLE", table.c_str(), 1);  // sbatch passes the environment on
  CompareOptions o;
  o.pipeline = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";
  o.only = {"soft", "stiff"};
  o.seeds = 4;
  o.first_seed = 1;
  o.exe = AMFLOW_FAKE_RUN;
  o.exec.task_exe = AMFLOW_EXE;  // compare-task is amflow's; the runs are the fake's
  o.progress = false;
  o.dir = out / "c";
  o.exec.kind = ExecutorOptions::Kind::kSlurm;
  o.exec.poll_s = 0.2;
  EXPECT_EQ(run_compare(o, nullptr), 1);
  ::unsetenv("AMFLOW_FAKE_TABLE");
  const auto j = compare_json(o.dir);
  std::map<std::string, nlohmann::json> failed;
  for (const auto& f : j["failed_runs"])
    failed[f["variant"].get<std::string>() + std::to_string(f["seed"].get<int>())] = f;
  ASSERT_EQ(failed.size(), 3u) << j["failed_runs"].dump(2);
  EXPECT_EQ(failed["stiff2"]["exit_status"], 3);
  EXPECT_EQ(failed["soft4"]["exit_status"], 128 + SIGSEGV);
  // The task died without writing its status: Slurm's verdict instead.
  EXPECT_EQ(failed["stiff3"]["exit_status"], 128 + SIGKILL);
  EXPECT_NE(failed["stiff3"]["lost"].get<std::string>().find("without a status"),
            std::string::npos);
  EXPECT_EQ(j["variants"][0]["metrics"]["success"]["rate"]["k"], 3);
  EXPECT_EQ(j["variants"][1]["metrics"]["success"]["rate"]["k"], 1);
  EXPECT_EQ(j["variants"][1]["metrics"]["success"]["rate"]["n"], 4);
  // Resumed with --rerun-failed through Slurm again: still the same three.
  CompareOptions r;
  r.pipeline = o.dir;
  r.exe = AMFLOW_FAKE_RUN;
  r.progress = false;
  EXPECT_EQ(run_compare(r, nullptr), 1);  // nothing to run; the failures are kept
  EXPECT_EQ(compare_json(o.dir)["failed_runs"].size(), 3u);
}
