#pragma once
// Helpers shared by the engine tests: run a pipeline given as text, with the
// test plugins and the built plugins on the search path.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/recorder.hpp"

namespace amflow::test {

#ifdef AMFLOW_EXE
/// The amflow command as a user runs it, with the test plugins (or the
/// folders of `plugin_path`) on the plugin path.
struct CliResult {
  int status;          ///< exit status (-1 if it did not exit)
  std::string output;  ///< stdout and stderr
};
inline CliResult amflow_cli(const std::string& args,
                            const std::string& plugin_path = AMFLOW_TEST_PLUGIN_DIR) {
  const std::string cmd = "AMFLOW_PLUGIN_PATH=" + plugin_path + " " AMFLOW_EXE " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}
#endif

inline std::vector<std::filesystem::path> plugin_dirs() {
  return {AMFLOW_TEST_PLUGIN_DIR, AMFLOW_BUILD_PLUGIN_DIR};
}

/// A fresh, empty folder for one test.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto d = std::filesystem::temp_directory_path() / "amflow-tests" /
                 (std::string(info->test_suite_name()) + "." + info->name() + "." + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::filesystem::path write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p;
}

/// The recorded series of `topic`. @throws std::runtime_error if none.
inline const Series& series(const Recorder& r, const std::string& topic) {
  for (const auto& s : r.series())
    if (s->topic == topic) return *s;
  throw std::runtime_error("no series " + topic);
}

/// The value of column `col` in row `row` of `s`. @throws std::runtime_error
/// if the series has no such column.
inline double at(const Series& s, std::size_t row, const std::string& col) {
  for (std::size_t c = 0; c < s.columns.size(); ++c)
    if (s.columns[c] == col) return s.values[row * s.columns.size() + c];
  throw std::runtime_error("no column " + col + " in " + s.topic);
}

/// A loaded, resolved pipeline that can be run once.
struct Loaded {
  PipelineConfig cfg;
  std::unique_ptr<PluginRegistry> registry;
  ResolvedGraph graph;
  Recorder recorder;

  RunResult run() {
    EngineOptions o;
    recorder.tap_recorded(graph, o.taps);
    Engine e(graph, std::move(o));
    return e.run();
  }
};

/// Reads, loads and resolves in one pass (as `amflow check` does).
inline std::unique_ptr<Loaded> load_file(const std::filesystem::path& file,
                                         const LoadOptions& opts = {},
                                         bool check_variants = false) {
  PrepareOptions po;
  po.plugin_dirs = plugin_dirs();
  po.check_variants = check_variants;
  auto p = prepare_pipeline(file, opts, po);
  auto l = std::make_unique<Loaded>();
  l->cfg = std::move(p->cfg);
  l->registry = std::move(p->registry);
  l->graph = std::move(p->graph);
  l->graph.pipeline = &l->cfg;  // moved with cfg
  return l;
}

inline std::unique_ptr<Loaded> load_text(const std::string& yaml, const LoadOptions& opts = {}) {
  const auto dir = temp_dir("pipeline");
  return load_file(write_file(dir / "pipeline.yaml", yaml), opts);
}

/// The full text of a configuration error (every diagnostic).
template <class F>
std::string config_error_of(F&& f) {
  try {
    f();
  } catch (const ConfigurationError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace amflow::test
