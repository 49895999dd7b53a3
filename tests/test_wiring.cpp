// Wiring that lives with the node: includes, variants and --set merge per
// node and per input; a type change drops what the new type does not
// declare, with a note; every independent error is reported in one pass.
#include <regex>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

// "input <- producer" of every resolved edge into `node`, in port order.
std::map<std::string, std::string> inputs_of(const ResolvedGraph& g, const std::string& node) {
  std::map<std::string, std::string> out;
  for (const auto& e : g.edges)
    if (g.nodes[e.to_node].config->name == node)
      out[e.input->port] = e.input->from_node + "." + e.input->from_port;
  return out;
}

std::vector<Diagnostic> errors_of(const fs::path& file, const LoadOptions& o = {}) {
  try {
    test::load_file(file, o, /*check_variants=*/true);
  } catch (const ConfigurationError& e) {
    return e.diagnostics();
  }
  return {};
}

const char* kBase = R"(amflow: 2
plugins: [testkit]
clock: { duration: 0.5 }
nodes:
  a: { type: counter, rate: 10 }
  b: { type: counter, rate: 10, params: { start: 5 } }
  dst: { type: sink, rate: 10, inputs: { in: a.out } }
  pair: { type: relay, rate: 10, inputs: { in: a.out } }
)";

}  // namespace

TEST(Wiring, AnIncludeChangesOneInputAndKeepsTheOthers) {
  const auto dir = test::temp_dir("p");
  test::write_file(dir / "base.yaml", kBase);
  auto l = test::load_file(test::write_file(dir / "top.yaml", R"(amflow: 2
include: [base.yaml]
nodes:
  dst: { inputs: { in: b.out } }
)"));
  EXPECT_EQ(inputs_of(l->graph, "dst"), (std::map<std::string, std::string>{{"in", "b.out"}}));
  EXPECT_EQ(inputs_of(l->graph, "pair"), (std::map<std::string, std::string>{{"in", "a.out"}}));
  // The including file's value carries its own location.
  EXPECT_NE(l->cfg.find_node("dst")->inputs[0].loc.file->find("top.yaml"), std::string::npos);
  const RunResult r = l->run();
  EXPECT_EQ(r.status, RunStatus::kCompleted) << r.message;
}

TEST(Wiring, SetRewiresAndNullDisconnectsAnOptionalInput) {
  LoadOptions o;
  o.sets = {"nodes.pair.inputs.in=b.out"};
  auto l = test::load_text(kBase, o);
  EXPECT_EQ(inputs_of(l->graph, "pair").at("in"), "b.out");
  // sink's input is required: disconnecting it is an error that says so.
  o.sets = {"nodes.dst.inputs.in=null"};
  const std::string msg = test::config_error_of([&] { test::load_text(kBase, o); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("required input 'dst.in' .* is not connected")))
      << msg;
}

TEST(Wiring, ATypeChangeDropsInheritedParamsAndInputsWithANote) {
  // counter declares `start`; relay does not, and has an input `in`.
  LoadOptions o;
  o.variant = "relay_b";
  const std::string yaml = std::string(kBase) + R"(variants:
  relay_b: { nodes.b.type: relay, nodes.b.inputs.in: a.out }
)";
  auto l = test::load_text(yaml, o);
  ASSERT_EQ(l->graph.notes.size(), 1u);
  const Diagnostic& n = l->graph.notes[0];
  EXPECT_EQ(n.key_path, "nodes.b.params.start");
  EXPECT_TRUE(std::regex_search(
      n.message, std::regex("parameter 'start' of 'counter' dropped: variant 'relay_b' \\(.*\\) "
                            "changed the node's type to 'relay', which does not declare it")))
      << n.message;
  EXPECT_EQ(n.loc.line, 6);
  EXPECT_EQ(inputs_of(l->graph, "b").at("in"), "a.out");
  EXPECT_EQ(l->run().status, RunStatus::kCompleted);
}

TEST(Wiring, WhatTheLayerThatChangesTheTypeSetsIsCheckedAgainstTheNewType) {
  LoadOptions o;
  o.variant = "typo";
  const std::string yaml = std::string(kBase) + R"(variants:
  typo: { nodes.b.type: relay, nodes.b.inputs.in: a.out, nodes.b.params.strat: 1 }
)";
  const std::string msg = test::config_error_of([&] { test::load_text(yaml, o); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("pipeline.yaml:10:58: error: nodes.b.params.strat: "
                                                "unknown parameter 'strat' for node type 'relay'")))
      << msg;
}

TEST(Wiring, AnInputFromANodeAVariantRemovedNamesTheVariant) {
  const auto dir = test::temp_dir("p");
  const auto file = test::write_file(dir / "p.yaml", std::string(kBase) + R"(variants:
  no_a: { nodes.a: null }
)");
  // amflow check (every variant resolved) reports it without --variant.
  const auto diags = errors_of(file);
  ASSERT_EQ(diags.size(), 2u) << ConfigurationError(diags).what();
  for (const auto& d : diags) {
    EXPECT_TRUE(std::regex_search(
        d.message,
        std::regex("^with variant 'no_a': input '(dst|pair).in' "
                   "takes 'a.out', but variant 'no_a' \\(.*p.yaml:10:3\\) removed node 'a'")))
        << d.message;
    EXPECT_EQ(d.loc.line, d.key_path == "nodes.dst.inputs.in" ? 7 : 8);
  }
}

TEST(Wiring, FiveIndependentErrorsInOnePassSortedWithoutKnockOns) {
  const auto dir = test::temp_dir("p");
  const auto file = test::write_file(dir / "p.yaml", R"(amflow: 2
plugins: [testkit, basic]
clock: { duration: -1 }
nodes:
  src: { type: countr, rate: 10 }
  gen: { type: signal_generator, rate: 10, params: { amplitud: 2 } }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
  dst2: { type: sink, rate: fast, inputs: { in: gen.signl } }
recrod: [gen.signal]
)");
  const auto diags = errors_of(file);
  const std::vector<std::pair<std::string, std::string>> want = {
      {"p.yaml:3:20", "clock.duration: must be a positive number of seconds"},
      {"p.yaml:5:16", "nodes.src.type: unknown node type 'countr'; did you mean 'counter'"},
      {"p.yaml:6:54", "nodes.gen.params.amplitud: unknown parameter 'amplitud'"},
      {"p.yaml:8:29", "nodes.dst2.rate: expected a number, got 'fast'"},
      {"p.yaml:8:49",
       "nodes.dst2.inputs.in: input 'dst2.in' takes 'gen.signl', but node 'gen' "
       "\\(signal_generator\\) has no output 'signl'; did you mean 'signal'"},
      {"p.yaml:9:1", "unknown key 'recrod'; did you mean 'record'"}};
  ASSERT_EQ(diags.size(), want.size()) << ConfigurationError(diags).what();
  for (std::size_t i = 0; i < want.size(); ++i) {
    const std::string loc = diags[i].loc.str();
    EXPECT_EQ(loc.substr(loc.size() - want[i].first.size()), want[i].first) << diags[i].str();
    EXPECT_TRUE(std::regex_search(diags[i].str(), std::regex(want[i].second))) << diags[i].str();
  }
  // dst's input comes from the node of unknown type: not reported again, and
  // dst2's bad rate is not also "needs a rate".
}

TEST(Wiring, AMissingPluginReportsOnlyItself) {
  const auto diags = errors_of(test::write_file(test::temp_dir("p") / "p.yaml", R"(amflow: 2
plugins: [testkit, no_such_plugin]
clock: { duration: 0.5 }
nodes:
  src: { type: from_the_missing_plugin, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
  est: { type: state_sink, rate: 10, inputs: { state: src.state } }
)"));
  ASSERT_EQ(diags.size(), 1u) << ConfigurationError(diags).what();
  EXPECT_TRUE(std::regex_search(diags[0].str(), std::regex("plugin 'no_such_plugin' not found")));
}

TEST(Wiring, TheOutdoorMainJobIsTheIndoorOneWithAnotherEstimator) {
  const fs::path dir = fs::path(AMFLOW_SOURCE_DIR) / "pipelines";
  auto indoor = test::load_file(dir / "peg_in_hole_indoor.yaml");
  auto outdoor = test::load_file(dir / "peg_in_hole_outdoor.yaml");
  for (const std::string n : {"sim", "ee_estimate", "policy", "controller", "metrics"})
    EXPECT_EQ(inputs_of(indoor->graph, n), inputs_of(outdoor->graph, n)) << n;
  EXPECT_EQ(inputs_of(outdoor->graph, "estimator"),
            (std::map<std::string, std::string>{
                {"imu", "sim.imu"}, {"lidar", "sim.lidar"}, {"initial_pose", "sim.mocap"}}));
  // The mocap estimator's `mocap` input is dropped, and said so.
  ASSERT_EQ(outdoor->graph.notes.size(), 1u);
  EXPECT_EQ(outdoor->graph.notes[0].key_path, "nodes.estimator.inputs.mocap");
  // The compare variants carry no wiring: with mocap they are the indoor graph.
  LoadOptions o;
  o.variant = "indoor_mpc";
  auto variant = test::load_file(dir / "peg_in_hole_compare.yaml", o);
  for (const std::string n : {"sim", "estimator", "ee_estimate", "policy", "controller", "metrics"})
    EXPECT_EQ(inputs_of(indoor->graph, n), inputs_of(variant->graph, n)) << n;
  auto sim_of = [](const ResolvedGraph& g) {
    const YNode doc = resolved_document(g);
    return to_yaml(*doc.find("nodes")->find("sim"));
  };
  EXPECT_EQ(sim_of(indoor->graph), sim_of(variant->graph));
  // MPC against IK is one line, the MPC's weights dropped with notes.
  o.variant = "ik_lio";
  auto ik = test::load_file(dir / "peg_in_hole_compare.yaml", o);
  EXPECT_EQ(ik->graph.nodes[ik->graph.find_node("controller")].config->type, "ik_controller");
  EXPECT_EQ(inputs_of(ik->graph, "controller"), inputs_of(indoor->graph, "controller"));
  std::set<std::string> dropped;
  for (const auto& n : ik->graph.notes) dropped.insert(n.key_path);
  EXPECT_TRUE(dropped.count("nodes.controller.params.w_attitude")) << dropped.size();
}
