// The plugin index (plugin_index.hpp): its listing is what loading the
// plugins gives; a stale entry (the file touched or replaced) or a file it
// does not list is loaded and the index rewritten; and its readers (the
// catalogs of commands and sinks, the search for a node type, the list of
// known types, `amflow --help`) trust a fresh entry without loading.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "amflow/framework/commands.hpp"
#include "amflow/framework/plugin_index.hpp"
#include "amflow/framework/run_session.hpp"
#include "amflow/framework/sinks.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

/// A folder of its own with copies of some test plugins.
fs::path plugin_copies(const std::vector<std::string>& names) {
  const fs::path d = test::temp_dir("plugins");
  for (const auto& n : names) {
    const std::string file = "amflow_" + n + ".so";
    fs::copy_file(fs::path(AMFLOW_TEST_PLUGIN_DIR) / file, d / file);
  }
  return d;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

void write_json(const fs::path& p, const nlohmann::json& j) { std::ofstream(p) << j.dump(1); }

/// Sets the "commands" of `file`'s entry in `dir`'s index (size and mtime
/// left as they are: the entry stays fresh, so only a reader that trusts it
/// shows them).
void plant_command(const fs::path& dir, const std::string& file, const std::string& name) {
  nlohmann::json j = read_json(dir / PluginIndex::kFileName);
  for (auto& p : j["plugins"])
    if (p["file"] == file) p["commands"] = {{{"name", name}, {"help", "planted in the index"}}};
  write_json(dir / PluginIndex::kFileName, j);
}

}  // namespace

TEST(PluginIndex, ListsWhatLoadingEachPluginGives) {
  // Every plugin of the tests (refused ones included) and of the build.
  for (const fs::path& dir : test::plugin_dirs()) {
    PluginIndex::write(dir);
    const PluginIndex index = PluginIndex::read({dir});  // back from index.json
    EXPECT_EQ(index.loaded(), 0u) << dir;
    const auto files = PluginRegistry::plugin_files({dir});
    ASSERT_EQ(index.plugins().size(), files.size());
    for (const fs::path& f : files) {
      const PluginIndexEntry* e = index.find_file(f.filename().string());
      ASSERT_NE(e, nullptr) << f;
      EXPECT_TRUE(e->from_index) << f;
      PluginRegistry reg({});
      std::shared_ptr<LoadedPlugin> p;
      try {
        p = reg.load(f.string());
      } catch (const PluginError& ex) {
        EXPECT_EQ(e->error, ex.what()) << f;
        continue;
      }
      EXPECT_EQ(e->error, "") << f;
      EXPECT_EQ(e->name, p->name);
      EXPECT_EQ(e->version, p->version);
      EXPECT_EQ(e->node_types, reg.type_names()) << f;
      try {
        const auto cmds = plugin_commands(p);
        ASSERT_EQ(e->commands.size(), cmds.size()) << f;
        for (std::size_t i = 0; i < cmds.size(); ++i) {
          EXPECT_EQ(e->commands[i].name, cmds[i].name);
          EXPECT_EQ(e->commands[i].help, cmds[i].help);
        }
      } catch (const PluginError& ex) {
        EXPECT_EQ(e->commands_error, ex.what()) << f;
      }
      const auto sinks = plugin_sinks(p);
      ASSERT_EQ(e->sinks.size(), sinks.size()) << f;
      for (std::size_t i = 0; i < sinks.size(); ++i) {
        const SinkSpec& a = e->sinks[i].spec;
        const SinkSpec& b = sinks[i].spec;
        EXPECT_EQ(e->sinks[i].name, sinks[i].name);
        EXPECT_EQ(a.doc(), b.doc());
        ASSERT_EQ(a.options().size(), b.options().size());
        for (std::size_t k = 0; k < a.options().size(); ++k) {
          EXPECT_EQ(a.options()[k].name, b.options()[k].name);
          EXPECT_EQ(a.options()[k].doc, b.options()[k].doc);
          EXPECT_EQ(a.options()[k].choices, b.options()[k].choices);
          EXPECT_EQ(a.options()[k].default_value, b.options()[k].default_value);
        }
      }
    }
  }
  // And the catalogs from the index are those of loading every plugin.
  const fs::path bare = plugin_copies({"testkit", "broken_command_table", "broken_no_manifest"});
  const CommandCatalog loaded = find_commands({bare});  // no index yet: loaded, index written
  ASSERT_TRUE(fs::exists(bare / PluginIndex::kFileName));
  const CommandCatalog indexed = find_commands({bare});
  EXPECT_EQ(PluginIndex::read({bare}).loaded(), 0u);
  ASSERT_EQ(indexed.commands.size(), loaded.commands.size());
  ASSERT_EQ(indexed.commands.size(), 1u);
  EXPECT_EQ(indexed.commands[0].name, "testkit-echo");
  EXPECT_EQ(indexed.commands[0].plugin, "testkit");
  EXPECT_EQ(indexed.errors, loaded.errors);
  EXPECT_EQ(indexed.errors.size(), 2u);  // no manifest, a command table of version 99
  const SinkCatalog sinks = find_sinks({bare});
  ASSERT_EQ(sinks.sinks.size(), 1u);
  EXPECT_EQ(sinks.sinks[0].name, "count-taps");
  EXPECT_EQ(sinks.sinks[0].spec.options()[1].choices, (std::vector<std::string>{"line", "none"}));
}

TEST(PluginIndex, AStaleEntryIsLoadedAndTheIndexRewritten) {
  const fs::path dir = plugin_copies({"testkit", "clashing_type"});
  const fs::path index_file = dir / PluginIndex::kFileName;
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 2u);  // no index: both loaded
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 0u);  // written: none
  plant_command(dir, "amflow_testkit.so", "from-the-index");
  EXPECT_NE(find_commands({dir}).find("from-the-index"), nullptr);  // trusted while fresh

  // Touched: its mtime differs. Loaded again (the planted command is gone),
  // the index rewritten, the other entry kept.
  const fs::path testkit = dir / "amflow_testkit.so";
  fs::last_write_time(testkit, fs::last_write_time(testkit) + std::chrono::seconds(5));
  PluginIndex r = PluginIndex::read({dir});
  EXPECT_EQ(r.loaded(), 1u);
  EXPECT_FALSE(r.find_file("amflow_testkit.so")->from_index);
  EXPECT_TRUE(r.find_file("amflow_clashing_type.so")->from_index);
  EXPECT_EQ(find_commands({dir}).find("from-the-index"), nullptr);
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 0u);

  // A file the index does not list is loaded; one that is gone drops out.
  fs::copy_file(fs::path(AMFLOW_TEST_PLUGIN_DIR) / "amflow_testkit.so", dir / "amflow_extra.so");
  fs::remove(dir / "amflow_clashing_type.so");
  r = PluginIndex::read({dir});
  EXPECT_EQ(r.loaded(), 1u);
  EXPECT_FALSE(r.find_file("amflow_extra.so")->from_index);
  EXPECT_EQ(r.find_file("amflow_clashing_type.so"), nullptr);
  const auto files = read_json(index_file)["plugins"];
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0]["file"], "amflow_extra.so");
  EXPECT_EQ(files[1]["file"], "amflow_testkit.so");

  // An index another amflow wrote (another ABI) is no index.
  nlohmann::json j = read_json(index_file);
  j["amflow"] = "SDK 0.0.1, ABI 1, another compiler";
  write_json(index_file, j);
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 2u);
  // Nor is a damaged one.
  std::ofstream(index_file) << "{ not json";
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 2u);
  EXPECT_EQ(PluginIndex::read({dir}).loaded(), 0u);
}

TEST(PluginIndex, AReplacedPluginIsReadAgain) {
  // In amflow processes: this one must not have loaded the file before it
  // is replaced (the dynamic loader would hand back the library it has).
  const fs::path dir = test::temp_dir("plugins");
  fs::copy_file(fs::path(AMFLOW_TEST_PLUGIN_DIR) / "amflow_testkit.so", dir / "amflow_x.so");
  auto r = test::amflow_cli("--help", dir.string());  // writes the index
  EXPECT_NE(r.output.find("testkit-echo"), std::string::npos) << r.output;
  auto entry = [&] {
    const nlohmann::json index = read_json(dir / PluginIndex::kFileName);
    for (const auto& p : index["plugins"])
      if (p["file"] == "amflow_x.so") return p;
    return nlohmann::json();
  };
  EXPECT_EQ(entry()["name"], "testkit");
  // Replaced (a new file renamed over it, as a build or an install does).
  fs::copy_file(fs::path(AMFLOW_TEST_PLUGIN_DIR) / "amflow_broken_command_table.so",
                dir / "new.tmp");
  fs::rename(dir / "new.tmp", dir / "amflow_x.so");
  r = test::amflow_cli("--help", dir.string());
  EXPECT_EQ(r.output.find("testkit-echo"), std::string::npos) << r.output;
  EXPECT_EQ(entry()["name"], "broken_command_table");
  EXPECT_NE(entry()["commands_error"].get<std::string>().find("command table of version 99"),
            std::string::npos);
}

TEST(PluginIndex, AnUnknownNodeTypeIsNamedFromTheIndexWithoutLoading) {
  const fs::path dir = plugin_copies({"testkit", "broken_command_table"});
  PluginIndex::write(dir);
  // A type only the index knows: it shows among the known types, so the
  // list came from the index and not from loading the plugins.
  nlohmann::json j = read_json(dir / PluginIndex::kFileName);
  for (auto& p : j["plugins"])
    if (p["file"] == "amflow_broken_command_table.so") p["node_types"].push_back("countre_indexed");
  write_json(dir / PluginIndex::kFileName, j);
  const fs::path yaml = test::write_file(dir / "p.yaml", R"(amflow: 2
plugins: []
nodes:
  src: { type: countr, rate: 10 }
)");
  PrepareOptions po;
  po.plugin_dirs = {dir};
  const std::string msg = test::config_error_of([&] { prepare_pipeline(yaml, {}, po); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("nodes.src.type: unknown node type 'countr'; did "
                                                "you mean 'counter'\\?; known: .*countre_indexed")))
      << msg;
  // A type the index places in a plugin: that plugin alone is loaded.
  test::write_file(yaml,
                   "amflow: 2\nplugins: []\nclock: { duration: 0.2 }\nnodes:\n"
                   "  src: { type: counter, rate: 10 }\n");
  const auto p = prepare_pipeline(yaml, {}, po);
  ASSERT_EQ(p->registry->plugins().size(), 1u);
  EXPECT_EQ(p->registry->plugins()[0]->name, "testkit");
  ASSERT_EQ(p->graph.notes.size(), 1u);
  EXPECT_NE(p->graph.notes[0].message.find("comes from plugin 'testkit'"), std::string::npos);
}

TEST(PluginIndex, ASinkFromTheIndexIsCreatedFromItsPlugin) {
  const auto out = test::temp_dir("run");
  RunRequest req;
  req.pipeline = test::write_file(out / "p.yaml", R"(amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
record: [src.out]
)");
  req.plugin_dirs = {AMFLOW_TEST_PLUGIN_DIR};
  req.run_dir = out / "r";
  req.sinks.push_back({"count-taps", {}});
  PluginIndex::write(AMFLOW_TEST_PLUGIN_DIR);
  RunSession session(req);
  const RunOutcome& o = session.run();
  ASSERT_EQ(o.exit_status(), 0) << o.result.message;
  ASSERT_EQ(o.sinks.size(), 2u);  // run.db's, then count-taps
  EXPECT_EQ(o.sinks[1].report.line, "count-taps: 10 messages");
}

TEST(PluginIndex, HelpListsCommandsFromTheIndex) {
  const fs::path dir = plugin_copies({"testkit"});
  auto r = test::amflow_cli("--help", dir.string());  // writes the index
  EXPECT_NE(r.output.find("testkit-echo"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(dir / PluginIndex::kFileName));
  plant_command(dir, "amflow_testkit.so", "from-the-index");
  r = test::amflow_cli("--help", dir.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::regex_search(
      r.output, std::regex("from-the-index +planted in the index \\[plugin testkit\\]")))
      << r.output;
  r = test::amflow_cli("run --help", dir.string());
  EXPECT_NE(r.output.find("--count-taps  Count the messages of some outputs (a test sink) "
                          "[plugin testkit]"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--count-taps-report {line, none}  what finish() reports (default line)"),
            std::string::npos)
      << r.output;
}
