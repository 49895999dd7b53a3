// Execution order and algebraic loops, over feedthrough edges only.
#include <algorithm>
#include <functional>

#include "graph_internal.hpp"

namespace amflow::detail {

void order_nodes(ResolvedGraph& g) {
  const std::size_t n = g.nodes.size();
  std::vector<std::vector<std::pair<int, const ResolvedEdge*>>> adj(n);
  std::vector<int> indeg(n, 0);
  for (const auto& e : g.edges) {
    const auto& in = g.nodes[e.to_node].type->spec.inputs()[e.to_port];
    if (!in.options.feedthrough || e.from_node == e.to_node) {
      if (e.from_node == e.to_node && in.options.feedthrough) {
        throw ConfigurationError(
            e.input->loc, g.edge_key(e),
            "algebraic loop: '" + g.edge_text(e) + "' feeds a node's own feedthrough input");
      }
      continue;
    }
    adj[e.from_node].push_back({e.to_node, &e});
    ++indeg[e.to_node];
  }
  std::vector<bool> done(n, false);
  for (std::size_t k = 0; k < n; ++k) {
    int pick = -1;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && indeg[i] == 0) {
        pick = static_cast<int>(i);
        break;
      }
    if (pick < 0) break;
    done[pick] = true;
    g.order.push_back(pick);
    for (auto [to, e] : adj[pick]) --indeg[to];
  }
  if (g.order.size() != n) {
    // Find one cycle among the remaining nodes and print it.
    std::vector<int> state(n, 0), parent_edge_node(n, -1);
    std::vector<const ResolvedEdge*> via(n, nullptr);
    std::vector<const ResolvedEdge*> cycle;
    std::function<bool(int)> dfs = [&](int u) {
      state[u] = 1;
      for (auto [v, e] : adj[u]) {
        if (done[v]) continue;
        if (state[v] == 1) {
          cycle.push_back(e);
          for (int w = u; w != v; w = parent_edge_node[w]) cycle.push_back(via[w]);
          std::reverse(cycle.begin(), cycle.end());
          return true;
        }
        if (state[v] == 0) {
          parent_edge_node[v] = u;
          via[v] = e;
          if (dfs(v)) return true;
        }
      }
      state[u] = 2;
      return false;
    };
    for (std::size_t i = 0; i < n && cycle.empty(); ++i)
      if (!done[i] && state[i] == 0) dfs(static_cast<int>(i));
    std::string path;
    for (const auto* e : cycle)
      path += "\n    " + g.edge_text(*e) + "   (" + e->input->loc.str() + ")";
    throw ConfigurationError(
        cycle.empty() ? Loc{} : cycle.front()->input->loc,
        cycle.empty() ? std::string("nodes") : g.edge_key(*cycle.front()),
        "algebraic loop: these edges all feed direct-feedthrough inputs, so no node "
        "can run first:" +
            path +
            "\n  break it with a node whose input is not feedthrough (a delay, or a "
            "simulator's command input)");
  }
}

}  // namespace amflow::detail
