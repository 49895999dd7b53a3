// Each deliberately broken plugin is rejected by the real loader with a
// message that says what is wrong; healthy plugins are indexed.
#include <algorithm>
#include <cstdio>
#include <regex>

#include "amflow/framework/commands.hpp"
#include "amflow/msgs/ee_plan.hpp"
#include "test_support.hpp"

using namespace amflow;

namespace {
std::string load_error(const std::string& name) {
  PluginRegistry reg(test::plugin_dirs());
  try {
    reg.load(name);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "(loaded)";
}
#define EXPECT_MATCH(text, pattern)                         \
  EXPECT_TRUE(std::regex_search(text, std::regex(pattern))) \
      << "text: " << text << "\npattern: " << pattern
}  // namespace

TEST(PluginLoader, LoadsHealthyPluginAndIndexesItsTypes) {
  PluginRegistry reg(test::plugin_dirs());
  const auto p = reg.load("testkit");
  EXPECT_EQ(p->name, "testkit");
  EXPECT_EQ(p->version, "1.0.0");
  const auto* t = reg.find_type("counter");
  ASSERT_NE(t, nullptr);
  ASSERT_EQ(t->spec.outputs().size(), 1u);
  EXPECT_EQ(t->spec.outputs()[0].type->name, "amflow.msgs.Scalar");
  EXPECT_EQ(reg.load("testkit"), p);  // loading twice returns the same plugin
}

TEST(PluginLoader, RejectsLibraryWithoutManifest) {
  EXPECT_MATCH(
      load_error("broken_no_manifest"),
      "amflow_broken_no_manifest.so' is not an amflow plugin: it does not export the symbol "
      "'amflow_plugin_manifest'");
}

TEST(PluginLoader, RejectsWrongAbiNamingBothVersionsWithoutCallingIt) {
  // The plugin's describe() and create() throw: reaching them would show
  // in the message instead of the ABI text.
  EXPECT_MATCH(load_error("broken_wrong_abi"),
               "built against amflow SDK ABI version 999, but this amflow uses ABI version " +
                   std::to_string(AMFLOW_SDK_ABI_VERSION) + ": rebuild");
}

TEST(PluginLoader, RejectsOtherCompilerOrStandardLibrary) {
  EXPECT_MATCH(load_error("broken_wrong_compiler"),
               "built with clang 3 / libc\\+\\+ 1000, but this amflow was built with gcc");
}

TEST(PluginLoader, QuotesDlerrorForMissingSymbol) {
  EXPECT_MATCH(load_error("broken_missing_symbol"),
               "cannot load plugin '.*amflow_broken_missing_symbol.so': .*undefined symbol: "
               "amflow_symbol_that_no_library_defines");
}

TEST(PluginLoader, QuotesDlerrorForFileThatIsNotASharedObject) {
  const auto dir = test::temp_dir("fake");
  test::write_file(dir / "amflow_fake.so", "this is not an ELF file\n");
  PluginRegistry reg({dir});
  try {
    reg.load("fake");
    FAIL() << "loaded a text file";
  } catch (const PluginError& e) {
    EXPECT_MATCH(std::string(e.what()),
                 "cannot load plugin '.*amflow_fake.so': .*(invalid ELF header|file too short)");
  }
}

TEST(PluginLoader, RejectsMessageLayoutOtherThanTheFrameworksNamingBothFingerprints) {
  // Same type name and sizeof as amflow.msgs.EePlan; the waypoint differs.
  const std::string msg = load_error("broken_plan_layout");
  EXPECT_MATCH(
      msg,
      "plugin 'broken_plan_layout' \\(.*amflow_broken_plan_layout.so\\): node type "
      "'old_planner' output 'plan' uses message type amflow.msgs.EePlan with layout "
      "fingerprint 0x[0-9a-f]{16}, but the amflow framework \\(SDK [0-9.]+, ABI " +
          std::to_string(AMFLOW_SDK_ABI_VERSION) +
          ".*\\) "
          "defines amflow.msgs.EePlan with layout fingerprint 0x[0-9a-f]{16}: .*rebuild the "
          "plugin against this SDK");
  char hex[24];
  std::snprintf(hex, sizeof hex, "0x%016llx",
                static_cast<unsigned long long>(message_type<msgs::EePlan>().fingerprint));
  EXPECT_NE(msg.find(std::string("defines amflow.msgs.EePlan with layout fingerprint ") + hex),
            std::string::npos)
      << msg;
  PluginRegistry reg(test::plugin_dirs());
  EXPECT_THROW(reg.load("broken_plan_layout"), PluginError);
  EXPECT_EQ(reg.find_type("old_planner"), nullptr);
}

TEST(PluginLoader, AcceptsPluginsWhoseMessagesMatchTheFramework) {
  PluginRegistry reg(test::plugin_dirs());
  EXPECT_NO_THROW(reg.load("testkit"));
  EXPECT_NO_THROW(reg.load("basic"));
  const auto& types = framework_message_types();
  EXPECT_EQ(types.size(), 10u);
}

TEST(PluginLoader, RejectsDuplicateTypeWithinPlugin) {
  EXPECT_MATCH(load_error("broken_duplicate_type"), "declares node type 'dup' twice");
}

TEST(PluginLoader, RejectsTypeAlreadyProvidedByAnotherPlugin) {
  PluginRegistry reg(test::plugin_dirs());
  reg.load("testkit");
  try {
    reg.load("clashing_type");
    FAIL() << "accepted a clashing type";
  } catch (const PluginError& e) {
    EXPECT_MATCH(std::string(e.what()),
                 "declares node type 'counter', already provided by plugin 'testkit'");
  }
  EXPECT_NE(reg.find_type("counter"), nullptr);  // the first one is still there
}

TEST(PluginLoader, MissingPluginListsSearchedPathsAndSuggests) {
  const std::string msg = load_error("testkti");
  EXPECT_MATCH(msg, "plugin 'testkti' not found; did you mean 'testkit'\\?");
  EXPECT_MATCH(msg, "searched: .*tests/plugins/amflow_testkti.so");
  EXPECT_MATCH(msg, "available plugins: .*testkit");
}

TEST(PluginLoader, ConstructorThrowIsContainedAndNamed) {
  auto l = test::load_text(
      "amflow: 2\nplugins: [broken_ctor_throws]\nnodes:\n  dev: { type: needs_hardware }\n");
  const std::string msg = test::config_error_of([&] { Engine e(l->graph, {}); });
  EXPECT_MATCH(
      msg,
      "pipeline.yaml:4:3: error: nodes.dev: node 'dev' \\(type 'needs_hardware' from plugin "
      "'broken_ctor_throws'\\): constructor threw: serial device /dev/ttyACM7 not found");
}

TEST(PluginLoader, StepThrowStopsTheRunNamingTheNode) {
  auto l = test::load_text(
      "amflow: 2\nplugins: [broken_step_throws]\nclock: { duration: 2.0 }\nnodes:\n  motor: { "
      "type: flaky }\n");
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kFaulted);
  EXPECT_MATCH(r.message,
               "node 'motor' \\(flaky\\) failed at t = 0.50* s: step threw: lost contact with the "
               "motor controller");
  EXPECT_EQ(r.nodes[0].steps, 51u);  // 0.00 .. 0.50 at 100 Hz
}

TEST(PluginLoader, LoadAllFindsEveryPluginAndReportsBrokenOnes) {
  PluginRegistry reg(test::plugin_dirs());
  const auto errors = reg.load_all();
  EXPECT_NE(reg.find_type("signal_generator"), nullptr);
  EXPECT_NE(reg.find_type("counter"), nullptr);
  // no manifest, wrong ABI, wrong compiler, missing symbol, duplicate type, message layout,
  // clashing type
  EXPECT_EQ(errors.size(), 7u) << ::testing::PrintToString(errors);
}

TEST(PluginLoader, ReadsContributedCommandsWithoutRunningThem) {
  PluginRegistry reg(test::plugin_dirs());
  const auto cmds = plugin_commands(reg.load("testkit"));
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_EQ(cmds[0].name, "testkit-echo");
  EXPECT_EQ(cmds[0].help, "Print the arguments (a test command)");
  EXPECT_EQ(cmds[0].plugin, "testkit");
  EXPECT_TRUE(plugin_commands(reg.load("basic")).empty());  // no table: no commands
}

TEST(PluginLoader, RejectsACommandTableOfAnotherLayoutVersion) {
  PluginRegistry reg(test::plugin_dirs());
  const auto p = reg.load("broken_command_table");  // its node type is fine
  EXPECT_NE(reg.find_type("command_table_idle"), nullptr);
  try {
    plugin_commands(p);
    ADD_FAILURE() << "accepted";
  } catch (const PluginError& e) {
    EXPECT_MATCH(std::string(e.what()),
                 "broken_command_table.so' has a command table of version 99, but this amflow "
                 "reads version 1: rebuild the plugin against this SDK");
  }
  // Finding commands goes on past it.
  const auto cat = find_commands(test::plugin_dirs());
  EXPECT_NE(cat.find("testkit-echo"), nullptr);
  EXPECT_EQ(cat.find("future-command"), nullptr);
  EXPECT_TRUE(std::any_of(cat.errors.begin(), cat.errors.end(), [](const std::string& e) {
    return e.find("command table of version 99") != std::string::npos;
  })) << ::testing::PrintToString(cat.errors);
}
