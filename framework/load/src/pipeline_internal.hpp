#pragma once
// Internal pieces of the pipeline loader (not installed): the layers
// (includes, variants, --set), variables and the schema, each in its own
// file; pipeline.cpp puts them together.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "amflow/framework/pipeline.hpp"

namespace amflow::detail {

/// Records what each layer does to the nodes of the document: a node whose
/// type changes (TypeChange, with what it inherits) or that is removed.
class LayerLog {
 public:
  /// Call before a layer changes `doc`.
  void before(const YNode& doc);
  /// Call after: compares with the snapshot taken by before().
  void after(const YNode& doc, const std::string& layer);
  /// Drops the removals of nodes that a later layer defined again.
  void settle(const YNode& doc);

  std::vector<TypeChange> changes;
  std::vector<NodeRemoval> removals;

 private:
  struct Snapshot {
    std::string type;
    std::vector<TypeChange::Entry> entries;
  };
  std::map<std::string, Snapshot> snap_;
};

/// Reads `file` and its includes into one document (fatal errors throw).
YNode load_with_includes(const std::filesystem::path& file, LayerLog& log);

/// Parses the document's `variants:` (kept in the document, not applied).
std::vector<VariantConfig> parse_variants(const YNode& doc, std::vector<Diagnostic>& diags);

/// Applies the chosen variant (or, if none, checks every variant's paths on
/// a scratch copy) and then the --set overrides, each as a layer.
void apply_overrides(YNode& doc, const std::vector<VariantConfig>& variants,
                     const LoadOptions& opts, LayerLog& log, std::vector<Diagnostic>& diags);

/// Substitutes $(vars) everywhere but in `vars` and `variants`; paths whose
/// substitution failed are added to `reported`.
void substitute_variables(YNode& doc, std::vector<Diagnostic>& diags,
                          std::set<std::string>& reported);

/// Checks the document against the schema and fills `cfg` (every section,
/// every error collected).
void read_schema(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags);

/// Reads the `faults:` section (after the clock: windows must lie in the run).
void read_faults(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags);

bool is_identifier(const std::string& s);
void check_keys(const YNode& m, const std::string& path, const std::vector<std::string>& allowed,
                std::vector<Diagnostic>& diags);

}  // namespace amflow::detail
