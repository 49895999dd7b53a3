// The `faults:` section of a pipeline document: each fault checked on its
// own (keys, target, kind, window, rate, the kind's parameters) and every
// error collected. What needs the plugins (does the node have that input,
// does the kind suit the message type) is resolve_graph's (graph_faults.cpp).
#include <algorithm>
#include <cmath>
#include <regex>

#include "pipeline_internal.hpp"

namespace amflow {

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kDrop:
      return "drop";
    case FaultKind::kDelay:
      return "delay";
    case FaultKind::kFreeze:
      return "freeze";
    case FaultKind::kNoise:
      return "noise";
    case FaultKind::kSpike:
      return "spike";
    case FaultKind::kNonfinite:
      return "nonfinite";
    case FaultKind::kDegrade:
      return "degrade";
    case FaultKind::kBlack:
      return "black";
    case FaultKind::kThrow:
      return "throw";
    case FaultKind::kOverrun:
      return "overrun";
  }
  return "?";
}

std::string FaultConfig::target_text() const {
  switch (target) {
    case Target::kInput:
      return "input '" + node + "." + port + "'";
    case Target::kOutput:
      return "output '" + node + "." + port + "'";
    case Target::kNode:
      return "node '" + node + "'";
  }
  return "?";
}

namespace detail {

namespace {

[[noreturn]] void fail(const Loc& l, const std::string& path, const std::string& msg) {
  throw ConfigurationError(l, path, msg);
}

struct KindInfo {
  FaultKind kind;
  const char* name;
  bool node;  ///< a node kind (else an edge kind)
  /// The parameters it takes: the first is required if `required`.
  std::vector<std::string> params;
  bool required;
};

const std::vector<KindInfo>& kinds() {
  static const std::vector<KindInfo> k = {
      {FaultKind::kDrop, "drop", false, {}, false},
      {FaultKind::kDelay, "delay", false, {"delay"}, true},
      {FaultKind::kFreeze, "freeze", false, {"restamp"}, false},
      {FaultKind::kNoise, "noise", false, {"sigma"}, true},
      {FaultKind::kSpike, "spike", false, {"magnitude"}, true},
      {FaultKind::kNonfinite, "nonfinite", false, {"value"}, false},
      {FaultKind::kDegrade, "degrade", false, {"keep"}, true},
      {FaultKind::kBlack, "black", false, {}, false},
      {FaultKind::kThrow, "throw", true, {}, false},
      {FaultKind::kOverrun, "overrun", true, {"duration"}, true},
  };
  return k;
}

std::vector<std::string> kind_names(bool node) {
  std::vector<std::string> v;
  for (const auto& k : kinds())
    if (k.node == node) v.push_back(k.name);
  return v;
}

const std::vector<std::string>& fault_keys() {
  static const std::vector<std::string> k = {"input", "output",  "node",     "kind",   "window",
                                             "rate",  "enabled", "delay",    "sigma",  "magnitude",
                                             "keep",  "value",   "duration", "restamp"};
  return k;
}

const std::regex& port_ref() {
  static const std::regex re(R"(^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*$)");
  return re;
}

/// The target: exactly one of input/output/node.
bool read_target(const YNode& m, const std::string& base, FaultConfig& f,
                 std::vector<Diagnostic>& diags) {
  std::vector<const YEntry*> given;
  for (const char* k : {"input", "output", "node"})
    if (const YEntry* e = m.find_entry(k)) given.push_back(e);
  if (given.empty()) {
    diags.push_back({f.loc, base,
                     "fault '" + f.name +
                         "' needs a target: one of 'input: node.input' (one connection), "
                         "'output: node.output' (every consumer of an output) or 'node: name' "
                         "(node kinds: throw, overrun)"});
    return false;
  }
  if (given.size() > 1) {
    diags.push_back({given[1]->key_loc, base + "." + given[1]->key,
                     "fault '" + f.name + "' has both '" + given[0]->key + "' and '" +
                         given[1]->key + "': give exactly one of input, output, node"});
    return false;
  }
  const YEntry& e = *given[0];
  const std::string path = base + "." + e.key;
  f.target_loc = e.value.loc();
  if (e.key == "node") {
    f.target = FaultConfig::Target::kNode;
    return collect(diags, [&] {
      f.node = yaml_string(e.value, path);
      if (!is_identifier(f.node))
        fail(e.value.loc(), path, "expected a node name, got '" + f.node + "'");
    });
  }
  f.target = e.key == "input" ? FaultConfig::Target::kInput : FaultConfig::Target::kOutput;
  std::smatch mm;
  if (!e.value.is_scalar() || !std::regex_match(e.value.text(), mm, port_ref())) {
    diags.push_back({e.value.loc(), path,
                     std::string("expected 'node.") + (e.key == "input" ? "input" : "output") +
                         "', got " + e.value.describe()});
    return false;
  }
  f.node = mm[1];
  f.port = mm[2];
  return true;
}

/// A parameter that must be a positive number of its unit.
void positive(const YNode& v, const std::string& path, const std::string& what, double& out,
              std::vector<Diagnostic>& diags) {
  collect(diags, [&] {
    out = yaml_double(v, path);
    if (!(out > 0) || !std::isfinite(out))
      fail(v.loc(), path, what + " must be a positive number, got " + v.text());
  });
}

bool read_params(const YNode& m, const std::string& base, const KindInfo& k, FaultConfig& f,
                 std::vector<Diagnostic>& diags) {
  const std::size_t before = diags.size();
  static const std::vector<std::string> all = {"delay", "sigma",    "magnitude", "keep",
                                               "value", "duration", "restamp"};
  for (const auto& e : m.entries()) {
    if (std::find(all.begin(), all.end(), e.key) == all.end()) continue;
    const std::string path = base + "." + e.key;
    if (std::find(k.params.begin(), k.params.end(), e.key) == k.params.end()) {
      diags.push_back(
          {e.key_loc, path,
           "parameter '" + e.key + "' does not apply to kind '" + k.name + "'" +
               (k.params.empty() ? " (it takes none)" : " (it takes: " + join(k.params) + ")")});
      continue;
    }
    const YNode& v = e.value;
    f.param_locs[e.key] = e.key_loc;
    if (e.key == "delay") positive(v, path, "delay (s)", f.delay, diags);
    if (e.key == "sigma") positive(v, path, "sigma", f.sigma, diags);
    if (e.key == "magnitude") positive(v, path, "magnitude", f.magnitude, diags);
    if (e.key == "duration") positive(v, path, "duration (s)", f.duration, diags);
    if (e.key == "keep")
      collect(diags, [&] {
        f.keep = yaml_double(v, path);
        if (!(f.keep >= 0 && f.keep <= 1))
          fail(v.loc(), path, "keep is the fraction of points kept, in [0, 1], got " + v.text());
      });
    if (e.key == "restamp") collect(diags, [&] { f.restamp = yaml_bool(v, path); });
    if (e.key == "value")
      collect(diags, [&] {
        const std::string& s = yaml_string(v, path);
        if (s == "inf")
          f.inf = true;
        else if (s != "nan")
          fail(v.loc(), path,
               "unknown value '" + s + "'" + did_you_mean(s, {"nan", "inf"}) + "; valid: nan, inf");
      });
  }
  if (k.required && !m.find(k.params[0]))
    diags.push_back({f.kind_loc, base + "." + k.params[0],
                     "kind '" + std::string(k.name) + "' needs '" + k.params[0] + "'"});
  return diags.size() == before;
}

bool read_timing(const YNode& m, const std::string& base, const ClockConfig& clock,
                 bool duration_ok, FaultConfig& f, std::vector<Diagnostic>& diags) {
  const std::size_t before = diags.size();
  if (const YNode* w = m.find("window")) {
    f.window_loc = w->loc();
    f.has_window = true;
    const std::string path = base + ".window";
    collect(diags, [&] {
      if (!w->is_seq() || w->items().size() != 2)
        fail(w->loc(), path, "expected [start, end] in seconds of sim time, got " + w->describe());
      f.start = yaml_double(w->items()[0], path + "[0]");
      f.end = yaml_double(w->items()[1], path + "[1]");
      if (!std::isfinite(f.start) || !std::isfinite(f.end))
        fail(w->loc(), path, "the window's ends must be finite");
      if (f.start < 0) fail(w->loc(), path, "the window starts before the run (start < 0)");
      if (f.start >= f.end)
        fail(w->loc(), path, "the window is empty: start must be before end ([start, end))");
      if (duration_ok && f.end > clock.duration)
        fail(w->loc(), path,
             "a window outside the run: it ends at " + w->items()[1].text() +
                 " s but clock.duration is " + fmt_double(clock.duration) + " s");
    });
  }
  if (const YNode* r = m.find("rate")) {
    f.rate_loc = r->loc();
    collect(diags, [&] {
      f.rate = yaml_double(*r, base + ".rate");
      if (!(f.rate > 0 && f.rate <= 1))
        fail(r->loc(), base + ".rate",
             "rate is a probability per message (per step for node faults), in (0, 1], got " +
                 r->text());
    });
  }
  if (!m.find("window") && !m.find("rate"))
    diags.push_back({f.loc, base,
                     "fault '" + f.name +
                         "' needs a 'window: [start, end]' (s of sim time), a 'rate' "
                         "(probability per message), or both"});
  return diags.size() == before;
}

void read_fault(const YEntry& e, const ClockConfig& clock, bool duration_ok, FaultConfig& f,
                std::vector<Diagnostic>& diags) {
  const std::string base = "faults." + e.key;
  const YNode& m = e.value;
  const std::size_t before = diags.size();
  check_keys(m, base, fault_keys(), diags);
  const bool target_ok = read_target(m, base, f, diags);
  if (const YNode* en = m.find("enabled"))
    collect(diags, [&] { f.enabled = yaml_bool(*en, base + ".enabled"); });
  read_timing(m, base, clock, duration_ok, f, diags);
  const YNode* k = m.find("kind");
  if (!k) {
    diags.push_back({f.loc, base + ".kind",
                     "fault '" + f.name + "' needs a 'kind'; edge kinds: " +
                         join(kind_names(false)) + "; node kinds: " + join(kind_names(true))});
  } else {
    f.kind_loc = k->loc();
    collect(diags, [&] {
      const std::string& s = yaml_string(*k, base + ".kind");
      const auto it = std::find_if(kinds().begin(), kinds().end(),
                                   [&](const KindInfo& i) { return s == i.name; });
      std::vector<std::string> all = kind_names(false);
      for (const auto& n : kind_names(true)) all.push_back(n);
      if (it == kinds().end())
        fail(k->loc(), base + ".kind",
             "unknown fault kind '" + s + "'" + did_you_mean(s, all) + "; edge kinds: " +
                 join(kind_names(false)) + "; node kinds: " + join(kind_names(true)));
      f.kind = it->kind;
      if (target_ok) {
        const bool node = f.target == FaultConfig::Target::kNode;
        if (it->node != node)
          fail(k->loc(), base + ".kind",
               "kind '" + s + "' " + (it->node ? "acts on a node's steps" : "acts on messages") +
                   ", but the target is " + f.target_text() + "; kinds for " +
                   (node ? "a node: " : "an input or output: ") + join(kind_names(node)));
      }
      read_params(m, base, *it, f, diags);
    });
  }
  f.valid = diags.size() == before;
}

}  // namespace

void read_faults(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  const YNode* fs = doc.find("faults");
  if (!fs || fs->is_null()) return;
  if (!fs->is_map()) {
    diags.push_back({fs->loc(), "faults",
                     "expected a mapping of fault names to faults, e.g. "
                     "{lidar_dropout: {input: estimator.lidar, kind: drop, window: [2, 3]}}"});
    return;
  }
  const bool duration_ok = !cfg.already_reported("clock.duration");
  for (const auto& e : fs->entries()) {
    if (e.value.is_null()) continue;  // removed by a layer (faults.x: null)
    FaultConfig f;
    f.name = e.key;
    f.loc = e.key_loc;
    if (!is_identifier(e.key)) {
      diags.push_back({e.key_loc, "faults." + e.key,
                       "fault names are identifiers ([A-Za-z_][A-Za-z0-9_]*): they name the "
                       "metrics faults.<name>.*"});
      continue;
    }
    if (!e.value.is_map()) {
      diags.push_back({e.value.loc(), "faults." + e.key,
                       "expected a mapping {input|output|node, kind, window and/or rate, ...}, "
                       "got " +
                           e.value.describe()});
      continue;
    }
    read_fault(e, cfg.clock, duration_ok, f, diags);
    cfg.faults.push_back(std::move(f));
  }
}

}  // namespace detail
}  // namespace amflow
