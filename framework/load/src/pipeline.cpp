// Loading a pipeline: the layers, the variables, the schema (each in its
// own file), put together here; and the scalar conversions every phase uses.
#include "amflow/framework/pipeline.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "pipeline_internal.hpp"

namespace fs = std::filesystem;

namespace amflow {

const char* to_string(ClockMode m) { return m == ClockMode::kSim ? "sim" : "realtime"; }
const char* to_string(FaultPolicy p) {
  switch (p) {
    case FaultPolicy::kStop:
      return "stop";
    case FaultPolicy::kHoldLast:
      return "hold_last";
    case FaultPolicy::kDisable:
      return "disable";
  }
  return "?";
}

const NodeConfig* PipelineConfig::find_node(const std::string& n) const {
  for (const auto& x : nodes)
    if (x.name == n) return &x;
  return nullptr;
}
std::vector<std::string> PipelineConfig::node_names() const {
  std::vector<std::string> v;
  for (const auto& x : nodes) v.push_back(x.name);
  return v;
}
const NodeRemoval* PipelineConfig::removal_of(const std::string& n) const {
  for (const auto& r : removals)
    if (r.node == n) return &r;
  return nullptr;
}
bool PipelineConfig::already_reported(const std::string& path) const {
  std::string p = path;
  while (true) {
    if (reported.count(p)) return true;
    const auto dot = p.rfind('.');
    if (dot == std::string::npos) return false;
    p.resize(dot);
  }
}

// ---------------------------------------------------------------- scalars

namespace {
[[noreturn]] void fail(const Loc& l, const std::string& path, const std::string& msg) {
  throw ConfigurationError(l, path, msg);
}
}  // namespace

const std::string& yaml_string(const YNode& n, const std::string& key_path) {
  if (!n.is_scalar()) fail(n.loc(), key_path, "expected a string, got " + n.describe());
  return n.text();
}

double yaml_double(const YNode& n, const std::string& key_path) {
  if (!n.is_scalar() || n.quoted())
    fail(n.loc(), key_path, "expected a number, got " + n.describe());
  const std::string& t = n.text();
  if (t == ".inf" || t == "+.inf") return INFINITY;
  if (t == "-.inf") return -INFINITY;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || std::isnan(v))
    fail(n.loc(), key_path, "expected a number, got '" + t + "'");
  return v;
}

std::int64_t yaml_int(const YNode& n, const std::string& key_path) {
  if (!n.is_scalar() || n.quoted())
    fail(n.loc(), key_path, "expected an integer, got " + n.describe());
  const std::string& t = n.text();
  std::int64_t v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size())
    fail(n.loc(), key_path, "expected an integer, got '" + t + "'");
  return v;
}

bool yaml_bool(const YNode& n, const std::string& key_path) {
  if (n.is_scalar() && !n.quoted()) {
    const std::string& t = n.text();
    if (t == "true" || t == "True" || t == "TRUE") return true;
    if (t == "false" || t == "False" || t == "FALSE") return false;
  }
  fail(n.loc(), key_path, "expected true or false, got " + n.describe());
}

// ---------------------------------------------------------------- loading

PipelineConfig read_pipeline(const fs::path& file, const LoadOptions& opts,
                             std::vector<Diagnostic>& diags) {
  PipelineConfig cfg;
  std::error_code ec;
  cfg.file = fs::weakly_canonical(file, ec);
  if (cfg.file.empty()) cfg.file = file;
  detail::LayerLog log;
  YNode doc;
  // A file that cannot be read or parsed stops here: nothing else to check.
  if (!detail::collect(diags, [&] { doc = detail::load_with_includes(file, log); })) return cfg;
  cfg.variants = detail::parse_variants(doc, diags);
  detail::apply_overrides(doc, cfg.variants, opts, log, diags);
  if (!opts.variant.empty()) cfg.variant = opts.variant;
  cfg.type_changes = std::move(log.changes);
  cfg.removals = std::move(log.removals);
  detail::substitute_variables(doc, diags, cfg.reported);
  detail::read_schema(doc, cfg, diags);
  if (opts.seed) cfg.clock.seed = *opts.seed;
  cfg.tree = std::move(doc);
  return cfg;
}

PipelineConfig load_pipeline(const fs::path& file, const LoadOptions& opts) {
  std::vector<Diagnostic> diags;
  PipelineConfig cfg = read_pipeline(file, opts, diags);
  if (!diags.empty()) throw ConfigurationError(sorted_diagnostics(std::move(diags)));
  return cfg;
}

}  // namespace amflow
