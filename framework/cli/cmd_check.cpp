// `amflow check` (every layer, plugin, type, port and parameter, every node
// configured) and `amflow graph` (the resolved graph as Graphviz DOT).
#include <cstdio>
#include <fstream>

#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "cli.hpp"

namespace amflow::cli {

namespace {

// Reads, loads and resolves; every phase's errors are reported together.
std::unique_ptr<PreparedPipeline> load(const Common& c, bool check_variants) {
  PrepareOptions po;
  po.check_variants = check_variants;
  auto p = prepare_pipeline(c.pipeline, c.options(), po);
  for (const auto& n : p->graph.notes) std::fprintf(stderr, "%s\n", note_text(n).c_str());
  return p;
}

int cmd_check(const Common& c) {
  auto l = load(c, /*check_variants=*/true);
  const auto& g = l->graph;
  // Constructing and configuring every node is part of checking: it catches
  // what only the node can know (a missing model file, an infeasible bound).
  { Engine engine(g, EngineOptions{}); }
  std::printf(
      "ok: pipeline '%s' (%s): %zu nodes, %zu inputs connected, mode %s, %.3g s, seed %llu\n",
      l->cfg.name.c_str(), l->cfg.file.c_str(), g.nodes.size(), g.edges.size(),
      to_string(l->cfg.clock.mode), l->cfg.clock.duration,
      static_cast<unsigned long long>(l->cfg.clock.seed));
  std::printf("  plugins:");
  for (const auto& p : l->registry->plugins())
    std::printf(" %s %s", p->name.c_str(), p->version.c_str());
  std::printf("\n  execution order:");
  for (int i : g.order) std::printf(" %s", g.nodes[i].config->name.c_str());
  std::printf("\n");
  if (!l->cfg.variants.empty()) {
    std::printf("  variants:");
    for (const auto& v : l->cfg.variants) std::printf(" %s", v.name.c_str());
    std::printf("\n");
  }
  std::printf("  all %zu nodes constructed and configured\n", g.nodes.size());
  return kExitOk;
}

int cmd_graph(const Common& c, const std::string& out) {
  auto l = load(c, false);
  const std::string dot = to_dot(l->graph);
  if (out.empty() || out == "-") {
    std::fputs(dot.c_str(), stdout);
  } else {
    std::ofstream f(out);
    f << dot;
    std::fprintf(stderr, "wrote %s (render with: dot -Tpng %s -o graph.png)\n", out.c_str(),
                 out.c_str());
  }
  return kExitOk;
}

}  // namespace

Command add_check(CLI::App& app) {
  auto c = std::make_shared<Common>();
  auto* check = app.add_subcommand(
      "check", "Validate a pipeline: plugins, types, ports, rates, loops, parameters");
  c->add(check);
  return {check, [c] { return cmd_check(*c); }};
}

Command add_graph(CLI::App& app) {
  auto c = std::make_shared<Common>();
  auto out = std::make_shared<std::string>();
  auto* graph = app.add_subcommand("graph", "Print the resolved graph in Graphviz DOT");
  c->add(graph);
  graph->add_option("-o,--output", *out, "Write to a file instead of stdout");
  return {graph, [c, out] { return cmd_graph(*c, *out); }};
}

}  // namespace amflow::cli
