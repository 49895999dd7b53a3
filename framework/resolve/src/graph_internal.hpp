#pragma once
// Internal pieces of graph resolution (not installed).

#include <string>
#include <vector>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/diagnostics.hpp"

namespace amflow::detail {

/// Index of the port called `name`, or -1.
int port_index(const std::vector<PortSpec>& ports, const std::string& name);
/// "name (type)" of each port, for error messages.
std::vector<std::string> port_names(const std::vector<PortSpec>& ports);
/// The ports' names.
std::vector<std::string> bare_names(const std::vector<PortSpec>& ports);
/// Checks every fault of `cfg` against the resolved nodes and edges of `g`
/// (graph_faults.cpp) and adds the enabled ones to g.faults.
void resolve_faults(const PipelineConfig& cfg, ResolvedGraph& g, std::vector<Diagnostic>& diags);
/// Fixes g.order (a node after every node that feeds one of its
/// feedthrough inputs; ties keep the pipeline's order). @throws
/// ConfigurationError on an algebraic loop, printing one cycle.
void order_nodes(ResolvedGraph& g);

}  // namespace amflow::detail
