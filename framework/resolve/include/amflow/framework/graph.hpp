#pragma once
/// @file
/// A pipeline resolved against its plugins: node types found, parameters
/// validated and completed with defaults, edges type-checked, execution
/// order fixed, algebraic loops rejected. Everything is checked here, before
/// any node is constructed.

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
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

/// A connection, from the consumer's `inputs:` entry that makes it.
struct ResolvedEdge {
  int from_node = -1, from_port = -1, to_node = -1, to_port = -1;
  const InputConfig* input = nullptr;  ///< the entry, in the consumer's NodeConfig
};

struct ResolvedRecord {
  int node = -1, port = -1;
  std::string topic;  ///< "node.port"
};

/// The pipeline's `video:` resolved: image outputs and the overlay's
/// TaskStatus output (see VideoConfig).
struct ResolvedVideo {
  bool present = false;
  std::vector<ResolvedRecord> views;
  bool has_status = false;
  ResolvedRecord status;
  double fps = 20.0;
  int height = 360;
};

/// An enabled fault of the pipeline's `faults:`, resolved against the graph.
struct ResolvedFault {
  const FaultConfig* config = nullptr;
  /// The faulted node (node kinds), the consumer (input) or the producer
  /// (output): an index into ResolvedGraph::nodes.
  int node = -1;
  int port = -1;  ///< input index (input), output index (output), -1 (node kinds)
  /// Indices into ResolvedGraph::edges of the connections it acts on
  /// (one for input, every consumer for output, none for node kinds).
  std::vector<int> edges;
  const MessageType* type = nullptr;  ///< the messages' type (edge kinds)
};

struct ResolvedGraph {
  const PipelineConfig* pipeline = nullptr;
  std::vector<ResolvedNode> nodes;
  std::vector<ResolvedEdge> edges;
  std::vector<ResolvedRecord> record;
  ResolvedVideo video;
  /// The enabled faults, in the order of the pipeline's `faults:`.
  std::vector<ResolvedFault> faults;
  /// Node indices in execution order: a node runs after every node that
  /// feeds one of its feedthrough inputs. Ties keep the pipeline's order.
  std::vector<int> order;
  /// What resolution dropped on purpose: parameters and inputs a node
  /// inherited from its previous type that its new type does not declare.
  std::vector<Diagnostic> notes;
  int find_node(const std::string& name) const;
  /// "producer.output -> consumer.input".
  std::string edge_text(const ResolvedEdge& e) const;
  /// The consumer's input key path, "nodes.NODE.inputs.INPUT".
  std::string edge_key(const ResolvedEdge& e) const;
};

/// Loads the plugins the pipeline lists into `registry` (the only step with
/// side effects), appending a diagnostic per plugin that fails; then, for a
/// node type no listed plugin provides, the other plugins on the search path
/// until one does, with a note in `notes`. Returns false if a listed plugin
/// failed.
bool load_plugins(const PipelineConfig& cfg, PluginRegistry& registry,
                  std::vector<Diagnostic>& diags, std::vector<Diagnostic>* notes = nullptr);

/// Resolves the graph against already loaded plugins, without side
/// effects, appending every diagnostic. Definitions the loader marked as
/// broken, and whatever refers to them, are skipped (no knock-on errors);
/// after a plugin failed, unknown node types are taken as its consequence.
ResolvedGraph resolve_graph(const PipelineConfig& cfg, const PluginRegistry& registry,
                            std::vector<Diagnostic>& diags, bool plugins_failed = false);

/// load_plugins + resolve_graph. @throws ConfigurationError with every
/// diagnostic found, sorted by file and line.
ResolvedGraph resolve_graph(const PipelineConfig& cfg, PluginRegistry& registry);

/// A pipeline read, its plugins loaded and its graph resolved.
struct PreparedPipeline {
  PipelineConfig cfg;
  std::unique_ptr<PluginRegistry> registry;
  ResolvedGraph graph;  ///< points into cfg and registry
};

/// Options of prepare_pipeline().
struct PrepareOptions {
  /// With no variant chosen, also resolve every variant of the pipeline and
  /// add its own errors (those the base pipeline does not have), naming it.
  bool check_variants = false;
  /// Plugin folders; empty: PluginRegistry::default_search_path() of the
  /// pipeline's folder.
  std::vector<std::filesystem::path> plugin_dirs;
};

/// Reads, loads and resolves in one pass, so that the errors of every phase
/// are reported together. @throws ConfigurationError with every diagnostic
/// found, sorted by file and line.
std::unique_ptr<PreparedPipeline> prepare_pipeline(const std::filesystem::path& file,
                                                   const LoadOptions& opts,
                                                   const PrepareOptions& popts = {});

/// Where a node finds the file that its string parameter `param_name` (of
/// value `value`) names: what Context::resolve_path returns. Absolute paths
/// as they are; relative ones against the folder of the file that set the
/// parameter (the working directory for --set), then each AMFLOW_DATA_PATH
/// entry, then the install prefix's share/amflow; the first that exists, else
/// the first candidate.
std::string resolve_param_path(const ResolvedNode& node, std::string_view param_name,
                               const std::string& value);

/// Validates one parameter value against its declaration (exposed for tests).
ParamValue convert_param(const ParamSpec& spec, const YNode& value, const std::string& key_path);

/// A parameter value as YAML text (for the resolved pipeline and docs).
std::string param_to_string(const ParamValue& v);

/// The resolved pipeline, with every default filled in, as a YAML document.
YNode resolved_document(const ResolvedGraph& g);

/// Graphviz DOT of the graph.
std::string to_dot(const ResolvedGraph& g);

}  // namespace amflow
