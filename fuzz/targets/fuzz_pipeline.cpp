// The pipeline loader: YAML text, includes, variables, variants and --set
// strings, then (when the loader found no error) resolution against the
// `basic` plugin, loaded once. The input is up to four parts separated by a
// line "#----" (a YAML comment, so any pipeline is itself a valid input):
//   0  main.yaml            the pipeline loaded
//   1  inc.yaml             for `include: [inc.yaml]`
//   2  common/base.yaml     for `include: [common/base.yaml]` (and nesting)
//   3  options              first line: the variant (may be empty); each
//                           further line: one --set string
// The pipeline's own `plugins:` list is not loaded (dlopen of whatever path
// the input names is neither safe nor fast); resolution uses the registry
// that holds `basic`, the plugin most example pipelines need.
#include <cstdint>
#include <memory>
#include <string>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "fuzz_util.hpp"

using namespace amflow;

namespace {

PluginRegistry& registry() {
  static std::unique_ptr<PluginRegistry> r = [] {
    auto reg = std::make_unique<PluginRegistry>(
        std::vector<std::filesystem::path>{AMFLOW_FUZZ_PLUGIN_DIR});
    reg->load("basic", "");  // throws (and so aborts the run) if the plugin is missing
    return reg;
  }();
  return *r;
}

bool has_error(const std::vector<Diagnostic>& d) { return !d.empty(); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  registry();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = fuzz::split_parts(fuzz::as_text(data, size), "#----");
  const auto main_file = fuzz::write_file("main.yaml", parts[0]);
  fuzz::write_file("inc.yaml", parts.size() > 1 ? parts[1] : "");
  fuzz::write_file("common/base.yaml", parts.size() > 2 ? parts[2] : "");
  LoadOptions opts;
  if (parts.size() > 3) {
    const auto lines = fuzz::split_lines(parts[3]);
    if (!lines.empty()) opts.variant = std::string(lines[0]);
    for (std::size_t i = 1; i < lines.size(); ++i) opts.sets.emplace_back(lines[i]);
  }
  std::vector<Diagnostic> diags;
  try {
    PipelineConfig cfg = read_pipeline(main_file, opts, diags);
    for (const auto& d : diags) (void)d.str();
    if (has_error(diags)) return 0;
    ResolvedGraph g = resolve_graph(cfg, registry(), diags);
    for (const auto& d : diags) (void)d.str();
    if (has_error(diags)) return 0;
    (void)resolved_document(g);
    (void)to_dot(g);
  } catch (const ConfigurationError& e) {
    (void)e.what();  // the documented way to fail
  }
  // Anything else escapes and libFuzzer reports it as a crash: the loader
  // promises located ConfigurationErrors only.
  return 0;
}
