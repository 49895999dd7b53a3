#pragma once
/// @file
/// Pipeline files (schema version 2): loading with includes, variants,
/// --set overrides and ${vars}, then schema checks. Each node names where
/// its inputs come from (`inputs: {imu: sim.imu}`), so every layer merges
/// per node and per input. See docs/pipelines.md.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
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

/// One input of a node: the output it takes its messages from.
struct InputConfig {
  std::string port;       ///< the node's input name
  Loc key_loc;            ///< of the input's key
  std::string from_node;  ///< producer node
  std::string from_port;  ///< producer output
  Loc loc;                ///< of the "node.output" value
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
  YNode params;                     ///< mapping (possibly empty)
  std::vector<InputConfig> inputs;  ///< connected inputs, as written
  /// False when the node's definition has an error already reported (no
  /// type, say): resolution skips it and everything that refers to it.
  bool valid = true;
};

/// What an injected fault does (docs/pipelines.md, "Faults"). Edge kinds
/// act on the messages of one connection, value kinds change a copy of a
/// standard message (amflow.msgs.*), node kinds act on a node's steps.
enum class FaultKind {
  kDrop,       ///< edge, any type: the message is not delivered
  kDelay,      ///< edge, any type: delivered `delay` s later, order kept
  kFreeze,     ///< edge, any type: replaced by the last message delivered before
  kNoise,      ///< value: Gaussian noise of `sigma` on every floating field
  kSpike,      ///< value: one random component gets +/- `magnitude`
  kNonfinite,  ///< value: every floating field NaN (or inf)
  kDegrade,    ///< PointCloud: a random fraction `keep` of the points survives
  kBlack,      ///< Image: every pixel zero
  kThrow,      ///< node: the step throws (the node's on_fault applies)
  kOverrun,    ///< node: the step takes `duration` s longer
};
const char* to_string(FaultKind k);

/// One entry of the pipeline's `faults:` section, checked against the
/// schema (the target is checked against the plugins by resolve_graph).
struct FaultConfig {
  enum class Target { kInput, kOutput, kNode };
  std::string name;  ///< identifier; metrics faults.<name>.*
  Loc loc;           ///< of the fault's key
  Target target = Target::kInput;
  std::string node;  ///< consumer (input), producer (output) or the faulted node
  std::string port;  ///< input or output name; "" for node faults
  Loc target_loc;    ///< of the input/output/node value
  FaultKind kind = FaultKind::kDrop;
  Loc kind_loc;
  bool has_window = false;
  double start = 0.0, end = 0.0;  ///< s of sim time, [start, end)
  Loc window_loc;
  double rate = 0.0;  ///< probability per message (per step); 0: every one
  Loc rate_loc;
  bool enabled = true;
  double delay = 0.0;                     ///< s (delay)
  double sigma = 0.0;                     ///< noise standard deviation, in the field's units
  double magnitude = 0.0;                 ///< spike size, in the field's units
  double keep = 0.0;                      ///< fraction of points kept (degrade)
  double duration = 0.0;                  ///< s (overrun)
  bool restamp = false;                   ///< freeze: the repeated message takes the new stamp
  bool inf = false;                       ///< nonfinite: +inf instead of NaN
  std::map<std::string, Loc> param_locs;  ///< where each kind parameter was set
  /// "input: a.b" / "output: a.b" / "node: a" as written, for messages.
  std::string target_text() const;
  /// False when the schema found an error in it (resolution skips it).
  bool valid = true;
};

struct RecordConfig {
  std::string node, port;
  Loc loc;
};

/// The pipeline's `video:` section: what `amflow run --video` films. The
/// views (Image outputs) go side by side, left to right, scaled to `height`;
/// the status output (a TaskStatus) is overlaid as time, phase and success.
struct VideoConfig {
  bool present = false;
  Loc loc;
  std::vector<RecordConfig> views;
  bool has_status = false;
  RecordConfig status;
  double fps = 20.0;  ///< frames per second of sim time
  int height = 360;   ///< px, of every view in the frame
};

/// A later layer (an including file, a variant, a --set) that gave a node
/// another type. What the node had before (parameters, inputs) and the new
/// type does not declare is not passed on: resolution drops it with a note.
struct TypeChange {
  std::string node, old_type, new_type;
  std::string layer;  ///< "variant 'ik_lio'", "file outdoor.yaml", "--set ..."
  Loc loc;            ///< where the new type was set
  struct Entry {
    std::string section;  ///< "params" or "inputs"
    std::string key;
    Loc loc;  ///< of the value, as inherited (a later re-set changes it)
  };
  std::vector<Entry> inherited;
};

/// A node removed by a later layer (`nodes.NAME: null`).
struct NodeRemoval {
  std::string node;
  std::string layer;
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
  std::vector<RecordConfig> record;
  VideoConfig video;
  std::vector<FaultConfig> faults;  ///< every fault, enabled or not, in file order
  std::vector<VariantConfig> variants;
  std::string variant;                   ///< the applied variant, or ""
  YNode tree;                            ///< the merged, substituted document
  std::vector<TypeChange> type_changes;  ///< in the order the layers applied
  std::vector<NodeRemoval> removals;     ///< nodes removed and not re-added
  /// Key paths whose errors were already reported (resolution does not
  /// report their knock-on errors).
  std::set<std::string> reported;

  /// The removal of node `n`, if a layer removed it.
  const NodeRemoval* removal_of(const std::string& n) const;
  /// Whether `path` or one of its parents has an error already.
  bool already_reported(const std::string& path) const;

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
/// diagnostic found, sorted by file and line.
PipelineConfig load_pipeline(const std::filesystem::path& file, const LoadOptions& opts = {});

/// Loads a pipeline as far as it can, appending every diagnostic to
/// `diags` instead of throwing, so that later phases (plugins, types,
/// inputs) can report their own independent errors in the same pass.
/// Definitions with errors are marked (NodeConfig::valid, `reported`).
PipelineConfig read_pipeline(const std::filesystem::path& file, const LoadOptions& opts,
                             std::vector<Diagnostic>& diags);

/// The schema version this amflow reads.
inline constexpr int kPipelineSchemaVersion = 2;

/// Applies one "a.b.c=value" override to a document (exposed for tests).
void apply_set(YNode& root, const std::string& path, YNode value, const Loc& loc);

/// Scalar conversions that throw located errors.
double yaml_double(const YNode& n, const std::string& key_path);
std::int64_t yaml_int(const YNode& n, const std::string& key_path);
bool yaml_bool(const YNode& n, const std::string& key_path);
const std::string& yaml_string(const YNode& n, const std::string& key_path);

}  // namespace amflow
