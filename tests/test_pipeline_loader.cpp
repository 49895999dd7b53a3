// Pipeline loading pieces: the located YAML tree, includes, variables,
// overrides and parameter conversion.
#include <regex>

#include "test_support.hpp"

using namespace amflow;
using test::config_error_of;

TEST(YamlTree, RemembersLineAndColumnOfEveryValue) {
  const YNode doc = load_yaml_string("a: 1\nb:\n  c: [x, y]\n", "mem.yaml");
  ASSERT_TRUE(doc.is_map());
  const YNode* c = doc.find("b")->find("c");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->loc().str(), "mem.yaml:3:6");
  EXPECT_EQ(c->items()[1].loc().str(), "mem.yaml:3:10");
  EXPECT_EQ(doc.find_entry("b")->key_loc.str(), "mem.yaml:2:1");
}

TEST(YamlTree, QuotedScalarsStayStrings) {
  const YNode doc = load_yaml_string("a: \"1\"\nb: 1\n", "mem");
  EXPECT_TRUE(doc.find("a")->quoted());
  EXPECT_FALSE(doc.find("b")->quoted());
  EXPECT_THROW(yaml_double(*doc.find("a"), "a"), ConfigurationError);
  EXPECT_DOUBLE_EQ(yaml_double(*doc.find("b"), "b"), 1.0);
}

TEST(YamlTree, MergeLetsTheOverlayWinAndKeepsOtherKeys) {
  YNode base = load_yaml_string("x: {a: 1, b: 2}\ny: [1, 2]\n", "base");
  const YNode over = load_yaml_string("x: {b: 3, c: 4}\ny: [9]\n", "over");
  merge_into(base, over);
  EXPECT_EQ(base.find("x")->find("a")->text(), "1");
  EXPECT_EQ(base.find("x")->find("b")->text(), "3");
  EXPECT_EQ(base.find("x")->find("b")->loc().file->c_str(), std::string("over"));
  EXPECT_EQ(base.find("x")->find("c")->text(), "4");
  ASSERT_EQ(base.find("y")->items().size(), 1u);  // lists are replaced, not appended
}

TEST(YamlTree, DuplicateKeysAreErrors) {
  const std::string msg = config_error_of([] { load_yaml_string("a: 1\na: 2\n", "dup.yaml"); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("dup.yaml:2:1: error: a: duplicate key 'a'")))
      << msg;
}

TEST(ApplySet, ReplacesExistingValuesAndCreatesParams) {
  YNode doc = load_yaml_string("nodes:\n  c: {type: x}\n", "p.yaml");
  const Loc loc{std::make_shared<const std::string>("--set"), 0, 0};
  apply_set(doc, "nodes.c.params.horizon", YNode::scalar("30", loc), loc);
  apply_set(doc, "nodes.c.type", YNode::scalar("y", loc), loc);
  EXPECT_EQ(doc.find("nodes")->find("c")->find("params")->find("horizon")->text(), "30");
  EXPECT_EQ(doc.find("nodes")->find("c")->find("type")->text(), "y");
}

TEST(ApplySet, RejectsPathsThroughMissingNodesWithSuggestion) {
  YNode doc = load_yaml_string("nodes:\n  controller: {type: x}\n", "p.yaml");
  const Loc loc{std::make_shared<const std::string>("--set nodes.controler.type=y"), 0, 0};
  const std::string msg = config_error_of(
      [&] { apply_set(doc, "nodes.controler.type", YNode::scalar("y", loc), loc); });
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("no key 'controler' under 'nodes'; did you mean 'controller'")))
      << msg;
}

TEST(ApplySet, IndexesListsAndRejectsBadIndices) {
  YNode doc = load_yaml_string("edges: [a.b -> c.d]\n", "p.yaml");
  const Loc loc{std::make_shared<const std::string>("--set"), 0, 0};
  apply_set(doc, "edges.0", YNode::scalar("x.y -> z.w", loc), loc);
  EXPECT_EQ(doc.find("edges")->items()[0].text(), "x.y -> z.w");
  const std::string msg =
      config_error_of([&] { apply_set(doc, "edges.3", YNode::scalar("q", loc), loc); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("is a list of 1 items; '3' is not a valid index")))
      << msg;
}

TEST(Vars, WholeScalarKeepsTypeAndPartialInterpolates) {
  auto l = test::load_text(R"(amflow: 2
plugins: [testkit, basic]
vars: { r: 25, shape: step, suffix: x }
clock: { duration: 0.2 }
nodes:
  src: { type: counter, rate: ${r} }
  gen: { type: signal_generator, rate: 10, params: { waveform: "${shape}" } }
  dst: { type: sink, rate: ${r}, inputs: { in: src.out } }
)");
  EXPECT_DOUBLE_EQ(*l->cfg.nodes[0].rate, 25.0);
  EXPECT_EQ(std::get<std::string>(l->graph.nodes[1].params.at("waveform")), "step");
}

TEST(Overrides, SetBeatsVariantBeatsFileAndVarsCanBeSet) {
  const std::string yaml = R"(amflow: 2
plugins: [testkit]
vars: { r: 10 }
clock: { duration: 0.5 }
nodes:
  src: { type: counter, rate: ${r}, params: { start: 1 } }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
variants:
  big: { nodes.src.params.start: 100 }
)";
  LoadOptions o;
  o.variant = "big";
  o.sets = {"nodes.src.params.start=7", "vars.r=40"};
  auto l = test::load_text(yaml, o);
  EXPECT_EQ(std::get<std::int64_t>(l->graph.nodes[0].params.at("start")), 7);
  EXPECT_DOUBLE_EQ(l->graph.nodes[0].rate, 40.0);
  const std::string msg = config_error_of([&] {
    LoadOptions bad;
    bad.variant = "bgi";
    test::load_text(yaml, bad);
  });
  EXPECT_TRUE(std::regex_search(
      msg, std::regex("unknown variant 'bgi'; did you mean 'big'\\?; defined: big")))
      << msg;
}

TEST(Overrides, MalformedSetIsAnError) {
  const std::string msg = config_error_of([] {
    LoadOptions o;
    o.sets = {"nodes.src.rate"};
    test::load_text("amflow: 2\nnodes: {}\n", o);
  });
  EXPECT_TRUE(std::regex_search(msg, std::regex("--set nodes.src.rate: error: expected KEY=VALUE")))
      << msg;
}

TEST(Params, ConvertChecksTypeRangeChoicesAndListSize) {
  ParamSpec d;
  d.name = "w";
  d.type = ParamType::kDoubleList;
  d.min = 0;
  d.list_size = 3;
  const YNode ok = load_yaml_string("[1, 2.5, 3]", "m");
  EXPECT_EQ(std::get<std::vector<double>>(convert_param(d, ok, "w")),
            (std::vector<double>{1, 2.5, 3}));
  const std::string neg =
      config_error_of([&] { convert_param(d, load_yaml_string("[1, -2, 3]", "m"), "w"); });
  EXPECT_TRUE(std::regex_search(neg, std::regex(R"(w\[1\]: value -2.0 is out of range >= 0.0)")))
      << neg;
  const std::string len =
      config_error_of([&] { convert_param(d, load_yaml_string("[1, 2]", "m"), "w"); });
  EXPECT_TRUE(std::regex_search(len, std::regex("expected 3 numbers, got 2"))) << len;
  ParamSpec b;
  b.type = ParamType::kBool;
  EXPECT_TRUE(std::get<bool>(convert_param(b, load_yaml_string("true", "m"), "b")));
  EXPECT_THROW(convert_param(b, load_yaml_string("yes please", "m"), "b"), ConfigurationError);
}

TEST(Suggestions, EditDistanceAndDidYouMean) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(did_you_mean("wbmcp", {"wbmpc", "ik_controller"}), "; did you mean 'wbmpc'?");
  EXPECT_EQ(did_you_mean("zzzzzz", {"wbmpc", "ik_controller"}), "");
}

TEST(ResolvedDocument, FillsEveryDefaultAndReloadsToTheSameGraph) {
  auto l = test::load_text(R"(amflow: 2
plugins: [basic]
clock: { duration: 0.5, seed: 9 }
nodes:
  gen: { type: signal_generator, params: { amplitude: 2 } }
)");
  const std::string text = to_yaml(resolved_document(l->graph));
  EXPECT_NE(text.find("noise_std: 0.0"), std::string::npos) << text;
  EXPECT_NE(text.find("rate: 100.0"), std::string::npos) << text;
  EXPECT_NE(text.find("seed: 9"), std::string::npos) << text;
  auto again = test::load_text(text);
  EXPECT_EQ(to_yaml(resolved_document(again->graph)), text);
}
