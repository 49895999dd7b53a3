// RunSession, the library face of a run: the main job driven through it
// alone (no CLI), its run folder and sinks, determinism, and what it refuses.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "amflow/framework/run_db.hpp"
#include "amflow/framework/run_session.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("amflow-session-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

RunRequest main_job(const fs::path& dir, std::uint64_t seed, double duration) {
  RunRequest req;
  req.pipeline = fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / "peg_in_hole_outdoor.yaml";
  req.load.seed = seed;
  req.load.sets = {"clock.duration=" + std::to_string(duration)};
  req.run_dir = dir;
  return req;
}

}  // namespace

TEST(RunSession, RunsTheMainJobThroughTheLibraryAlone) {
  TempDir tmp;
  RunSession session(main_job(tmp.path / "a", 1, 3.0));
  EXPECT_EQ(session.config().name, "peg_in_hole_outdoor");
  EXPECT_GE(session.graph().nodes.size(), 6u);
  const RunOutcome& out = session.run();
  ASSERT_EQ(out.result.status, RunStatus::kCompleted) << out.result.message;
  EXPECT_EQ(out.exit_status(), 0);
  EXPECT_EQ(out.folder, tmp.path / "a");
  for (const char* f : {"pipeline.yaml", "provenance.json", "metrics.json", "log.txt", "run.db"})
    EXPECT_TRUE(fs::exists(out.folder / f)) << f;
  EXPECT_NEAR(out.result.sim_time.seconds(), 3.0, 1e-9);
  EXPECT_EQ(out.result.metrics.at("engine.faults"), 0.0);
  const RunFolderSummary s = read_run_folder(out.folder);
  EXPECT_EQ(s.status, "completed");
  const std::string summary = summary_text(session, out);
  EXPECT_NE(summary.find("run 'peg_in_hole_outdoor' seed 1 completed"), std::string::npos)
      << summary;
  EXPECT_NE(summary.find("run folder: " + out.folder.string()), std::string::npos);
  EXPECT_THROW(session.run(), std::logic_error);
}

TEST(RunSession, TheSameSeedGivesTheSameMetricsJsonBytes) {
  TempDir tmp;
  RunSession a(main_job(tmp.path / "a", 7, 2.0)), b(main_job(tmp.path / "b", 7, 2.0));
  a.run();
  b.run();
  // metrics.json leaves the wall-clock figures out of the comparison.
  auto strip = [](std::string text) {
    std::stringstream in(text), out;
    for (std::string line; std::getline(in, line);)
      if (line.find("wall") == std::string::npos && line.find("engine.") == std::string::npos)
        out << line << "\n";
    return out.str();
  };
  const std::string ma = slurp(tmp.path / "a" / "metrics.json");
  EXPECT_FALSE(ma.empty());
  EXPECT_EQ(strip(ma), strip(slurp(tmp.path / "b" / "metrics.json")));
}

TEST(RunSession, WithoutAFolderItRunsAndWritesNothing) {
  RunRequest req;
  req.pipeline = fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / "examples" / "pid_mass.yaml";
  req.load.seed = 3;
  req.write_folder = false;
  RunSession session(req);
  const RunOutcome& out = session.run();
  EXPECT_EQ(out.exit_status(), 0);
  EXPECT_TRUE(out.folder.empty());
  EXPECT_GT(out.result.metrics.count("rms_error"), 0u);
}

namespace {

// A run of pid_mass with `sink` asked for is refused with exit status 2 and
// a message holding `text`, before anything runs.
void expect_refused(const std::string& sink, const std::string& text) {
  TempDir tmp;
  RunRequest req;
  req.pipeline = fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / "examples" / "pid_mass.yaml";
  req.run_dir = tmp.path / "r";
  req.sinks.push_back({sink, {}});
  RunSession session(req);
  try {
    session.run();
    ADD_FAILURE() << "no refusal of sink " << sink;
  } catch (const RunRefused& e) {
    EXPECT_EQ(e.exit_status(), 2);
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path / "r" / "metrics.json")) << "something ran";
}

}  // namespace

TEST(RunSession, RefusesAnUnknownSinkNamingTheOnesThereAre) {
  expect_refused("vidoe", "no sink 'vidoe'; sinks: video");
}

TEST(RunSession, RefusesTheVideoOfAPipelineWithoutAVideoSection) {
  expect_refused("video", "the pipeline has no 'video:' section");
}

TEST(RunSession, ABadPipelineIsALocatedConfigurationError) {
  RunRequest req;
  req.pipeline = fs::path(AMFLOW_SOURCE_DIR) / "pipelines" / "examples" / "pid_mass.yaml";
  req.load.sets = {"nodes.pid.params.kpp=1"};
  try {
    RunSession session(req);
    FAIL() << "no error";
  } catch (const ConfigurationError& e) {
    ASSERT_FALSE(e.diagnostics().empty());
    EXPECT_NE(e.diagnostics()[0].str().find("kpp"), std::string::npos) << e.diagnostics()[0].str();
  }
}

namespace {

// A pipeline whose node writes into the run folder through ${run_dir}.
RunRequest run_dir_writer(const fs::path& dir) {
  RunRequest req;
  req.pipeline = test::write_file(dir / "writer.yaml", R"(amflow: 2
name: writer
plugins: [testkit]
clock: { duration: 0.5 }
vars: { base: map }
nodes:
  w: { type: file_writer, params: { file: ${run_dir}/${base}.pcd } }
)");
  req.plugin_dirs = test::plugin_dirs();
  return req;
}

}  // namespace

TEST(RunSession, RunDirInAFileParameterIsTheRunFolder) {
  TempDir tmp;
  RunRequest req = run_dir_writer(tmp.path);
  req.out_root = tmp.path / "runs";  // relative or not, ${run_dir} is absolute
  RunSession session(req);
  const RunOutcome& out = session.run();
  ASSERT_EQ(out.exit_status(), 0) << out.result.message;
  ASSERT_FALSE(out.folder.empty());
  EXPECT_EQ(slurp(out.folder / "map.pcd"), "written by w\n");
  EXPECT_EQ(out.result.metrics.at("w.written"), 1.0);
  // The resolved pipeline keeps the variable, not one run's folder.
  EXPECT_NE(slurp(out.folder / "pipeline.yaml").find("${run_dir}/map.pcd"), std::string::npos);
}

TEST(RunSession, RunDirWithoutARunFolderIsALocatedError) {
  TempDir tmp;
  RunRequest req = run_dir_writer(tmp.path);
  req.write_folder = false;
  RunSession session(req);
  try {
    session.run();
    FAIL() << "no error";
  } catch (const ConfigurationError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].str(),
              (tmp.path / "writer.yaml").string() +
                  ":7:43: error: nodes.w.params.file: '${run_dir}/map.pcd' names ${run_dir}, the "
                  "run's folder, but this run has none (it writes no run folder); give the "
                  "parameter a path of its own");
  }
  EXPECT_FALSE(fs::exists(tmp.path / "map.pcd"));
}

TEST(RunSession, RunDirIsNoVariableAPipelineMayDefine) {
  TempDir tmp;
  RunRequest req = run_dir_writer(tmp.path);
  req.load.sets = {"vars.run_dir=/tmp"};
  try {
    RunSession session(req);
    FAIL() << "no error";
  } catch (const ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("vars.run_dir: 'run_dir' is set by the run"),
              std::string::npos)
        << e.what();
  }
}
