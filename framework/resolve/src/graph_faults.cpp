// Resolution of the pipeline's faults against the graph: the target node
// and port exist, an input is connected, an output has consumers, and the
// kind suits the messages' type. Every fault is checked, enabled or not
// (a base pipeline's faults that variants switch on must be right too);
// only the enabled ones go into ResolvedGraph::faults.
#include "amflow/framework/fault_values.hpp"
#include "graph_internal.hpp"

namespace amflow::detail {

namespace {

struct FaultResolver {
  const PipelineConfig& cfg;
  ResolvedGraph& g;
  std::vector<Diagnostic>& diags;

  void error(const FaultConfig& f, const Loc& loc, const std::string& key, const std::string& msg) {
    diags.push_back({loc, "faults." + f.name + (key.empty() ? "" : "." + key),
                     "fault '" + f.name + "': " + msg});
  }
  std::string target_key(const FaultConfig& f) {
    return f.target == FaultConfig::Target::kInput    ? "input"
           : f.target == FaultConfig::Target::kOutput ? "output"
                                                      : "node";
  }

  /// The target node's index, or -1 (reported unless a consequence).
  int node(const FaultConfig& f) {
    const int idx = g.find_node(f.node);
    if (idx >= 0) return g.nodes[idx].type ? idx : -1;  // a broken node is reported already
    if (const NodeRemoval* rm = cfg.removal_of(f.node)) {
      error(f, f.target_loc, target_key(f),
            "targets node '" + f.node + "', but " + rm->layer + " removed it (" + rm->loc.str() +
                ")");
      return -1;
    }
    error(f, f.target_loc, target_key(f),
          "no node named '" + f.node + "'" + did_you_mean(f.node, cfg.node_names()) +
              "; nodes: " + join(cfg.node_names()));
    return -1;
  }

  bool edge_target(const FaultConfig& f, int ni, ResolvedFault& r) {
    const ResolvedNode& n = g.nodes[ni];
    const NodeSpec& spec = n.type->spec;
    const bool input = f.target == FaultConfig::Target::kInput;
    const auto& ports = input ? spec.inputs() : spec.outputs();
    r.port = port_index(ports, f.port);
    if (r.port < 0) {
      error(f, f.target_loc, target_key(f),
            "node '" + f.node + "' (" + n.config->type + ") has no " +
                (input ? "input" : "output") + " '" + f.port + "'" +
                did_you_mean(f.port, bare_names(ports)) + "; " + (input ? "inputs" : "outputs") +
                ": " + (ports.empty() ? "(none)" : join(port_names(ports))));
      return false;
    }
    r.type = ports[r.port].type;
    for (std::size_t i = 0; i < g.edges.size(); ++i) {
      const auto& e = g.edges[i];
      if (input ? (e.to_node == ni && e.to_port == r.port)
                : (e.from_node == ni && e.from_port == r.port))
        r.edges.push_back(static_cast<int>(i));
    }
    if (r.edges.empty()) {
      error(f, f.target_loc, target_key(f),
            input ? "input '" + f.node + "." + f.port + "' is not connected: nothing to fault"
                  : "output '" + f.node + "." + f.port +
                        "' has no consumers (no node takes it as an input): nothing to fault");
      return false;
    }
    std::string why;
    if (!value_fault_supported(f.kind, f.restamp, *r.type, why)) {
      const auto rs = f.param_locs.find("restamp");
      const bool on_restamp = f.kind == FaultKind::kFreeze && rs != f.param_locs.end();
      error(f, on_restamp ? rs->second : f.kind_loc, on_restamp ? "restamp" : "kind",
            f.target_text() + " carries " + std::string(r.type->name) + ": " + why);
      return false;
    }
    return true;
  }

  void run() {
    for (const auto& f : cfg.faults) {
      if (!f.valid) continue;
      ResolvedFault r;
      r.config = &f;
      r.node = node(f);
      if (r.node < 0) continue;
      if (f.target != FaultConfig::Target::kNode && !edge_target(f, r.node, r)) continue;
      if (f.enabled) g.faults.push_back(std::move(r));
    }
  }
};

}  // namespace

void resolve_faults(const PipelineConfig& cfg, ResolvedGraph& g, std::vector<Diagnostic>& diags) {
  FaultResolver{cfg, g, diags}.run();
}

}  // namespace amflow::detail
