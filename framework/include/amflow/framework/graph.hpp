#pragma once
/// @file
/// A pipeline resolved against its plugins: node types found, parameters
/// validated and completed with defaults, edges type-checked, execution
/// order fixed, algebraic loops rejected. Everything is checked here, before
/// any node is constructed.

#include <map>
#include <string>
#include <vector>

#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/plugin_registry.hpp"

namespace amflow {

struct ResolvedNode {
  const NodeConfig* config = nullptr;
  const NodeTypeEntry* type = nullptr;
  std::map<std::string, ParamValue, std::less<>> params;  ///< every declared parameter
  std::map<std::string, Loc, std::less<>> param_locs;     ///< where each set value came from
  double rate = 0.0;                                      ///< Hz; 0 if triggered
  int trigger_input = -1;                                 ///< index into type->spec.inputs(), or -1
};

struct ResolvedEdge {
  int from_node = -1, from_port = -1, to_node = -1, to_port = -1;
  const EdgeConfig* config = nullptr;
};

struct ResolvedRecord {
  int node = -1, port = -1;
  std::string topic;  ///< "node.port"
};

struct ResolvedGraph {
  const PipelineConfig* pipeline = nullptr;
  std::vector<ResolvedNode> nodes;
  std::vector<ResolvedEdge> edges;
  std::vector<ResolvedRecord> record;
  /// Node indices in execution order: a node runs after every node that
  /// feeds one of its feedthrough inputs. Ties keep the pipeline's order.
  std::vector<int> order;
  int find_node(const std::string& name) const;
};

/// Loads the pipeline's plugins into `registry` and resolves the graph.
/// @throws ConfigurationError with every diagnostic found.
ResolvedGraph resolve_graph(const PipelineConfig& cfg, PluginRegistry& registry);

/// Validates one parameter value against its declaration (exposed for tests).
ParamValue convert_param(const ParamSpec& spec, const YNode& value, const std::string& key_path);

/// A parameter value as YAML text (for the resolved pipeline and docs).
std::string param_to_string(const ParamValue& v);

/// The resolved pipeline, with every default filled in, as a YAML document.
YNode resolved_document(const ResolvedGraph& g);

/// Graphviz DOT of the graph.
std::string to_dot(const ResolvedGraph& g);

}  // namespace amflow
