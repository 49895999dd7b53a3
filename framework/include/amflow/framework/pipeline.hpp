#pragma once
/// @file
/// Pipeline files (schema version 1): loading with includes, variants,
/// --set overrides and ${vars}, then schema checks. See docs/pipelines.md.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "amflow/framework/diagnostics.hpp"
#include "amflow/framework/yaml_tree.hpp"

namespace amflow {

enum class ClockMode { kSim, kRealtime };
/// What the engine does when a node's step throws or publishes a non-finite
/// command: stop the run (default), keep the node running but drop that
/// step's outputs (downstream holds the last good message), or stop stepping
/// the node for the rest of the run.
enum class FaultPolicy { kStop, kHoldLast, kDisable };

const char* to_string(ClockMode m);
const char* to_string(FaultPolicy p);

struct ClockConfig {
  ClockMode mode = ClockMode::kSim;
  double duration = 10.0;  ///< s of (sim or wall) time
  std::uint64_t seed = 0;  ///< run seed; every random stream derives from it
  Loc loc;
};

struct NodeConfig {
  std::string name;
  Loc loc;  ///< of the node's key
  std::string type;
  Loc type_loc;
  std::optional<double> rate;  ///< Hz
  Loc rate_loc;
  std::string trigger;  ///< input name that activates the node, or ""
  Loc trigger_loc;
  FaultPolicy on_fault = FaultPolicy::kStop;
  double latency = 0.0;  ///< s; > 0 makes the node asynchronous
  Loc latency_loc;
  YNode params;  ///< mapping (possibly empty)
};

struct EdgeConfig {
  std::string from_node, from_port, to_node, to_port;
  Loc loc;
  std::string text() const {
    return from_node + "." + from_port + " -> " + to_node + "." + to_port;
  }
};

struct RecordConfig {
  std::string node, port;
  Loc loc;
};

struct VariantConfig {
  std::string name;
  Loc loc;
  /// key path → value, applied like --set.
  std::vector<std::pair<std::string, YNode>> sets;
  std::vector<Loc> set_locs;
};

/// A pipeline after includes, variant, overrides and variables, checked
/// against the schema (but not yet against the plugins: see resolve_graph).
struct PipelineConfig {
  std::filesystem::path file;  ///< the top-level file
  std::string name;
  std::string description;
  std::vector<std::pair<std::string, Loc>> plugins;
  ClockConfig clock;
  std::vector<NodeConfig> nodes;
  std::vector<EdgeConfig> edges;
  std::vector<RecordConfig> record;
  std::vector<VariantConfig> variants;
  std::string variant;  ///< the applied variant, or ""
  YNode tree;           ///< the merged, substituted document

  const NodeConfig* find_node(const std::string& n) const;
  std::vector<std::string> node_names() const;
};

/// Options of load_pipeline().
struct LoadOptions {
  std::vector<std::string> sets;      ///< "key.path=value" overrides, applied in order
  std::string variant;                ///< a name from `variants:`, or ""
  std::optional<std::uint64_t> seed;  ///< overrides clock.seed
};

/// Loads and checks a pipeline. @throws ConfigurationError with every
/// diagnostic found.
PipelineConfig load_pipeline(const std::filesystem::path& file, const LoadOptions& opts = {});

/// Applies one "a.b.c=value" override to a document (exposed for tests).
void apply_set(YNode& root, const std::string& path, YNode value, const Loc& loc);

/// Scalar conversions that throw located errors.
double yaml_double(const YNode& n, const std::string& key_path);
std::int64_t yaml_int(const YNode& n, const std::string& key_path);
bool yaml_bool(const YNode& n, const std::string& key_path);
const std::string& yaml_string(const YNode& n, const std::string& key_path);

}  // namespace amflow
