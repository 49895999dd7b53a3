// run.db as a flight recorder: runs killed with SIGKILL at random moments
// leave folders that read_run_folder() (and `amflow report`) read, holding
// the series up to within a commit period of the kill; SIGINT and SIGTERM
// end a run cleanly, every node's stop() having run.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <regex>
#include <thread>

#include "amflow/framework/run_db.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

const std::string kExample = std::string(AMFLOW_SOURCE_DIR) + "/pipelines/examples/pid_mass.yaml";

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Starts `amflow run` of the PID example, paced to the wall clock (sim
/// time ~ wall time since recording began), into `dir`.
pid_t start_run(const fs::path& dir, double duration) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string d = "--set=clock.duration=" + std::to_string(duration);
    execl(AMFLOW_EXE, AMFLOW_EXE, "run", kExample.c_str(), "-q", "--set=clock.mode=realtime",
          d.c_str(), "--run-dir", dir.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int wait_status(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return -1;
}

double number(const RunFolderSummary& s, const std::string& key) {
  const auto it = s.info.find(key);
  return it == s.info.end() ? std::nan("") : std::stod(it->second);
}

}  // namespace

TEST(FlightRecorder, TwentySigkillsAtRandomMomentsLeaveReadableFolders) {
  const fs::path root = test::temp_dir("killed");
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> when(0.0, 2.6);
  int recording = 0;
  // The commit period is 1 s; the rest is the scheduler's slack on a busy
  // machine (the test runs beside others).
  constexpr double kSlack = 0.75;
  for (int i = 0; i < 20; ++i) {
    const fs::path dir = root / ("kill" + std::to_string(i));
    const double k = when(rng);
    const pid_t pid = start_run(dir, 30.0);
    std::this_thread::sleep_for(std::chrono::duration<double>(k));
    const double killed_at = unix_now();
    kill(pid, SIGKILL);
    ASSERT_EQ(wait_status(pid), 128 + SIGKILL);
    SCOPED_TRACE("kill " + std::to_string(i) + " after " + std::to_string(k) + " s");
    if (!fs::exists(dir)) continue;  // killed before it made its folder
    RunFolderSummary s;
    ASSERT_NO_THROW(s = read_run_folder(dir));
    if (s.status == "not started") {
      // Killed while loading the pipeline: the folder says so.
      EXPECT_FALSE(s.has_metrics_json);
      continue;
    }
    ++recording;
    EXPECT_EQ(s.status, "killed");
    EXPECT_TRUE(s.has_pipeline);
    EXPECT_TRUE(s.has_provenance);
    EXPECT_FALSE(s.has_metrics_json);  // written at the end only
    // A series' table appears with its first commit of rows.
    ASSERT_LE(s.series.size(), 3u);
    const double started = number(s, "recording_started_unix");
    ASSERT_TRUE(std::isfinite(started));
    const double elapsed = killed_at - started;  // ~ sim time reached at the kill
    if (elapsed > 1.0 + kSlack) {
      EXPECT_EQ(s.series.size(), 3u);
    }
    for (const auto& se : s.series) {
      SCOPED_TRACE(se.topic);
      if (elapsed > 1.0 + kSlack) {
        ASSERT_GT(se.rows, 0u);
        EXPECT_GE(se.last_t, elapsed - 1.0 - kSlack);
      }
      if (se.rows) {
        EXPECT_LE(se.last_t, elapsed + 0.05);
        // Rows are complete up to the last commit: 100-1000 Hz series from
        // t = 0 with no gap.
        EXPECT_GE(static_cast<double>(se.rows), se.last_t * 100.0 - 1.0);
      }
    }
    // The metrics so far (the engine's) were committed with the rows.
    if (s.commits > 1) {
      EXPECT_TRUE(s.metrics.count("engine.sim_time"));
    }
  }
  EXPECT_GE(recording, 15) << "most kills must land while the run records";
  // `amflow report` reads a killed folder and says what it holds.
  const std::string cmd = std::string(AMFLOW_EXE) + " report --no-plots " +
                          (root / "kill19").string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_EQ(pclose(p), 0) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("seed 1: (killed|not started)"))) << out;
}

TEST(FlightRecorder, SigintAndSigtermEndTheRunCleanlyWithStopCalled) {
  const fs::path root = test::temp_dir("stopped");
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path dir = root / std::to_string(sig);
    const pid_t pid = start_run(dir, 30.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    kill(pid, sig);
    EXPECT_EQ(wait_status(pid), 128 + sig) << "exit status 128 + the signal";
    const RunFolderSummary s = read_run_folder(dir);
    EXPECT_EQ(s.status, "interrupted");
    EXPECT_TRUE(std::regex_search(s.message, std::regex("^interrupted at t = ")))
        << s.message;
    EXPECT_TRUE(s.has_metrics_json);
    // tracking_metrics sets its metrics in stop(): stop() ran.
    EXPECT_TRUE(s.metrics.count("rms_error"));
    EXPECT_TRUE(s.metrics.count("samples"));
    EXPECT_GT(s.sim_time, 0.2);
    EXPECT_LT(s.sim_time, 29.0);
    for (const auto& se : s.series) EXPECT_NEAR(se.last_t, s.sim_time, 0.011) << se.topic;
    // Folded back into one file.
    EXPECT_FALSE(fs::exists(dir / "run.db-wal"));
  }
}

TEST(FlightRecorder, CompletedRunsCommitWhileTheyGoAndEndInOneFile) {
  const fs::path dir = test::temp_dir("completed") / "r";
  const pid_t pid = start_run(dir, 2.5);
  EXPECT_EQ(wait_status(pid), 0);
  const RunFolderSummary s = read_run_folder(dir);
  EXPECT_EQ(s.status, "completed");
  EXPECT_GE(s.commits, 3u) << "the first, at least one while it ran, the last";
  EXPECT_FALSE(fs::exists(dir / "run.db-wal"));
  ASSERT_EQ(s.series.size(), 3u);
  for (const auto& se : s.series) {
    if (se.topic == "plant.position") {
      EXPECT_EQ(se.rows, 2500u);
    }
    if (se.topic == "reference.signal") {
      EXPECT_EQ(se.rows, 250u);
    }
    if (se.topic == "pid.command") {
      EXPECT_EQ(se.rows, 500u);
    }
  }
}

TEST(FlightRecorder, ReadRunFolderNamesWhatIsWrong) {
  EXPECT_THROW(
      {
        try {
          read_run_folder("/nonexistent/run");
        } catch (const std::runtime_error& e) {
          EXPECT_TRUE(std::regex_search(e.what(), std::regex("/nonexistent/run does not exist")));
          throw;
        }
      },
      std::runtime_error);
  const fs::path dir = test::temp_dir("notarun");
  test::write_file(dir / "run.db", "this is not a database, just text that is long enough......");
  try {
    read_run_folder(dir);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("run.db")) ) << e.what();
  }
}
