// Variables and the schema of a pipeline document: every section is
// checked on its own and every error collected, so that one pass reports
// all of them.
#include <algorithm>
#include <cmath>
#include <regex>
#include <set>

#include "pipeline_internal.hpp"

namespace amflow::detail {

namespace {
[[noreturn]] void fail(const Loc& l, const std::string& path, const std::string& msg) {
  throw ConfigurationError(l, path, msg);
}
}  // namespace

bool is_identifier(const std::string& s) {
  static const std::regex re(R"([A-Za-z_][A-Za-z0-9_]*)");
  return std::regex_match(s, re);
}

void check_keys(const YNode& m, const std::string& path, const std::vector<std::string>& allowed,
                std::vector<Diagnostic>& diags) {
  for (const auto& e : m.entries()) {
    if (std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
      diags.push_back({e.key_loc, path.empty() ? e.key : path + "." + e.key,
                       "unknown key '" + e.key + "'" + did_you_mean(e.key, allowed) +
                           "; valid keys: " + join(allowed)});
    }
  }
}

// ---------------------------------------------------------------- vars

namespace {

std::regex& var_regex() {
  static std::regex re(R"(\$\(([A-Za-z_][A-Za-z0-9_]*)\))");  // see protect_variables()
  return re;
}

// Variables only the run knows, left as they are for the engine: the run's
// folder (EngineOptions::run_dir).
bool run_time_variable(const std::string& name) { return name == "run_dir"; }

std::string unknown_variable(const std::string& name, const YNode& vars) {
  return "unknown variable '${" + name + "}'" + did_you_mean(name, vars.keys()) +
         "; defined: " + (vars.keys().empty() ? "(none)" : join(vars.keys()));
}

void substitute(YNode& n, const YNode& vars, const std::string& path,
                std::vector<Diagnostic>& diags, std::set<std::string>& reported) {
  if (n.is_scalar()) {
    const std::string& t = n.text();
    if (t.find("$(") == std::string::npos) return;
    std::smatch m;
    // A scalar that is exactly one variable takes the variable's value (and
    // so its type: a number stays a number).
    if (std::regex_match(t, m, var_regex()) && !run_time_variable(m[1].str())) {
      const YNode* v = vars.find(m[1].str());
      if (!v) {
        diags.push_back({n.loc(), path, unknown_variable(m[1].str(), vars)});
        reported.insert(path);
        return;
      }
      const Loc keep = n.loc();
      n = *v;
      n.set_loc(keep);
      // A variable whose value names ${run_dir} (vars are not substituted).
      if (n.is_scalar() && n.text().find("$(run_dir)") != std::string::npos)
        n.set_text(std::regex_replace(n.text(), std::regex(R"(\$\(run_dir\))"), "$${run_dir}"));
      return;
    }
    std::string out;
    auto begin = t.cbegin();
    for (std::sregex_iterator it(t.begin(), t.end(), var_regex()), end; it != end; ++it) {
      const auto& mm = *it;
      out.append(begin, mm[0].first);
      begin = mm[0].second;
      if (run_time_variable(mm[1].str())) {
        out += "${" + mm[1].str() + "}";
        continue;
      }
      const YNode* v = vars.find(mm[1].str());
      if (!v || !v->is_scalar()) {
        diags.push_back({n.loc(), path, unknown_variable(mm[1].str(), vars)});
        reported.insert(path);
        return;
      }
      out += std::regex_replace(v->text(), std::regex(R"(\$\(run_dir\))"), "$${run_dir}");
    }
    out.append(begin, t.cend());
    n.set_text(out);
    return;
  }
  if (n.is_map())
    for (auto& e : n.entries())
      substitute(e.value, vars, path.empty() ? e.key : path + "." + e.key, diags, reported);
  if (n.is_seq())
    for (std::size_t i = 0; i < n.items().size(); ++i)
      substitute(n.items()[i], vars, path + "[" + std::to_string(i) + "]", diags, reported);
}

}  // namespace

void substitute_variables(YNode& doc, std::vector<Diagnostic>& diags,
                          std::set<std::string>& reported) {
  YNode vars = YNode::map(doc.loc());
  if (const YNode* v = doc.find("vars")) {
    if (!v->is_map()) {
      diags.push_back({v->loc(), "vars", "expected a mapping of names to values"});
    } else {
      vars = *v;
      for (const auto& e : vars.entries())
        if (!is_identifier(e.key))
          diags.push_back({e.key_loc, "vars." + e.key,
                           "variable names are identifiers ([A-Za-z_][A-Za-z0-9_]*)"});
        else if (run_time_variable(e.key))
          diags.push_back({e.key_loc, "vars." + e.key,
                           "'" + e.key + "' is set by the run (${" + e.key +
                               "}: the run's folder); choose another name"});
    }
  }
  for (auto& e : doc.entries())
    if (e.key != "vars" && e.key != "variants") substitute(e.value, vars, e.key, diags, reported);
}

// ---------------------------------------------------------------- schema

namespace {

const std::regex& port_ref_regex() {
  static const std::regex re(R"(^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*$)");
  return re;
}

void read_header(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  if (const YNode* v = doc.find("amflow")) {
    collect(diags, [&] {
      const auto ver = yaml_int(*v, "amflow");
      if (ver == 1)
        fail(v->loc(), "amflow",
             "schema version 1 (a global 'edges:' list) is not read any more: write 'amflow: 2' "
             "and give each node its inputs, e.g. the edge 'sim.imu -> estimator.imu' becomes "
             "'inputs: {imu: sim.imu}' under nodes.estimator (docs/pipelines.md, \"Wiring\")");
      if (ver != kPipelineSchemaVersion)
        fail(v->loc(), "amflow",
             "unsupported schema version " + std::to_string(ver) + "; this amflow reads version " +
                 std::to_string(kPipelineSchemaVersion));
    });
  } else {
    diags.push_back(
        {doc.loc(), "amflow", "missing 'amflow: 2' (the schema version) at the top of the file"});
  }
  if (const YNode* v = doc.find("name")) {
    collect(diags, [&] {
      cfg.name = yaml_string(*v, "name");
      if (!std::regex_match(cfg.name, std::regex(R"([A-Za-z0-9_.-]+)")))
        fail(v->loc(), "name",
             "names may contain letters, digits, '_', '-' and '.' (it names the run folder)");
    });
  } else {
    cfg.name = cfg.file.stem().string();
  }
  if (const YNode* v = doc.find("description"))
    collect(diags, [&] { cfg.description = yaml_string(*v, "description"); });
  if (const YNode* v = doc.find("edges"))
    diags.push_back({v->loc(), "edges",
                     "'edges:' was the wiring of schema version 1; in version 2 each node names "
                     "where its inputs come from: move 'a.out -> b.in' to 'inputs: {in: a.out}' "
                     "under nodes.b (docs/pipelines.md, \"Wiring\")"});
}

void read_plugins(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  const YNode* v = doc.find("plugins");
  if (!v) return;
  if (!v->is_seq()) {
    diags.push_back({v->loc(), "plugins",
                     "expected a list of plugin names, e.g. [sim_mujoco, controller_wbmpc]"});
    return;
  }
  for (std::size_t i = 0; i < v->items().size(); ++i)
    collect(diags, [&] {
      const auto& item = v->items()[i];
      cfg.plugins.emplace_back(yaml_string(item, "plugins[" + std::to_string(i) + "]"), item.loc());
    });
}

void read_clock(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  cfg.clock.loc = doc.loc();
  const YNode* c = doc.find("clock");
  if (!c) return;
  cfg.clock.loc = c->loc();
  if (!c->is_map()) {
    diags.push_back({c->loc(), "clock", "expected a mapping {mode, duration, seed}"});
    return;
  }
  check_keys(*c, "clock", {"mode", "duration", "seed"}, diags);
  if (const YNode* m = c->find("mode"))
    collect(diags, [&] {
      const auto& s = yaml_string(*m, "clock.mode");
      if (s == "sim")
        cfg.clock.mode = ClockMode::kSim;
      else if (s == "realtime")
        cfg.clock.mode = ClockMode::kRealtime;
      else
        fail(m->loc(), "clock.mode",
             "unknown mode '" + s + "'" + did_you_mean(s, {"sim", "realtime"}) +
                 "; valid: sim, realtime");
    });
  if (const YNode* d = c->find("duration"))
    if (!collect(diags, [&] {
          cfg.clock.duration = yaml_double(*d, "clock.duration");
          if (!(cfg.clock.duration > 0) || !std::isfinite(cfg.clock.duration))
            fail(d->loc(), "clock.duration",
                 "must be a positive number of seconds, got " + d->text());
        }))
      cfg.reported.insert("clock.duration");
  if (const YNode* s = c->find("seed"))
    collect(diags, [&] {
      const auto v = yaml_int(*s, "clock.seed");
      if (v < 0) fail(s->loc(), "clock.seed", "must be a non-negative integer");
      cfg.clock.seed = static_cast<std::uint64_t>(v);
    });
}

void read_inputs(const YNode& m, const std::string& base, NodeConfig& n,
                 std::vector<Diagnostic>& diags, std::set<std::string>& reported) {
  const YNode* ins = m.find("inputs");
  if (!ins || ins->is_null()) return;
  if (!ins->is_map()) {
    diags.push_back({ins->loc(), base + ".inputs",
                     "expected a mapping of input names to 'node.output', e.g. "
                     "{imu: sim.imu, mocap: sim.mocap}"});
    reported.insert(base + ".inputs");
    return;
  }
  for (const auto& e : ins->entries()) {
    const std::string path = base + ".inputs." + e.key;
    // null or "" leaves the input unconnected (a layer disconnecting it).
    if (e.value.is_null() || (e.value.is_scalar() && e.value.text().empty())) continue;
    std::smatch mm;
    if (!e.value.is_scalar() || !std::regex_match(e.value.text(), mm, port_ref_regex())) {
      diags.push_back({e.value.loc(), path,
                       "expected 'node.output' (the producer of input '" + e.key + "'), got " +
                           e.value.describe()});
      reported.insert(path);
      continue;
    }
    n.inputs.push_back({e.key, e.key_loc, mm[1], mm[2], e.value.loc()});
  }
}

void read_node_settings(const YNode& m, const std::string& base, NodeConfig& n,
                        std::vector<Diagnostic>& diags, std::set<std::string>& reported) {
  // `rate: null` unsets a rate an earlier layer gave (to use a trigger).
  if (const YNode* r = m.find("rate"); r && !r->is_null()) {
    n.rate_loc = r->loc();
    if (!collect(diags, [&] {
          const double hz = yaml_double(*r, base + ".rate");
          if (!(hz > 0) || hz > 1e6 || !std::isfinite(hz))
            fail(r->loc(), base + ".rate", "rate must be in (0, 1e6] Hz, got " + r->text());
          n.rate = hz;
        }))
      reported.insert(base + ".rate");
  }
  if (const YNode* t = m.find("trigger")) {
    n.trigger_loc = t->loc();
    if (!collect(diags, [&] { n.trigger = yaml_string(*t, base + ".trigger"); }))
      reported.insert(base + ".rate");  // no activation to check either
  }
  if (const YNode* f = m.find("on_fault")) {
    collect(diags, [&] {
      const auto& s = yaml_string(*f, base + ".on_fault");
      if (s == "stop")
        n.on_fault = FaultPolicy::kStop;
      else if (s == "hold_last")
        n.on_fault = FaultPolicy::kHoldLast;
      else if (s == "disable")
        n.on_fault = FaultPolicy::kDisable;
      else
        fail(f->loc(), base + ".on_fault",
             "unknown policy '" + s + "'" + did_you_mean(s, {"stop", "hold_last", "disable"}) +
                 "; valid: stop, hold_last, disable");
    });
  }
  if (const YNode* l = m.find("latency")) {
    n.latency_loc = l->loc();
    if (!collect(diags, [&] {
          n.latency = yaml_double(*l, base + ".latency");
          if (!(n.latency >= 0) || !std::isfinite(n.latency))
            fail(l->loc(), base + ".latency", "latency must be a non-negative number of seconds");
        }))
      reported.insert(base + ".latency");
  }
  if (const YNode* p = m.find("params")) {
    if (p->is_map()) {
      n.params = *p;
    } else if (!p->is_null()) {
      diags.push_back(
          {p->loc(), base + ".params", "expected a mapping of parameter names to values"});
      reported.insert(base + ".params");
    }
  }
}

void read_nodes(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  const YNode* ns = doc.find("nodes");
  if (!ns) {
    diags.push_back({doc.loc(), "nodes", "missing 'nodes' (a pipeline needs at least one node)"});
    return;
  }
  if (!ns->is_map()) {
    diags.push_back({ns->loc(), "nodes", "expected a mapping of node names to node definitions"});
    return;
  }
  for (const auto& e : ns->entries()) {
    const std::string base = "nodes." + e.key;
    if (e.value.is_null() && cfg.removal_of(e.key)) continue;  // removed by a layer
    NodeConfig n;
    n.name = e.key;
    n.loc = e.key_loc;
    n.params = YNode::map(e.value.loc());
    if (!is_identifier(e.key)) {
      diags.push_back({e.key_loc, base, "node names are identifiers ([A-Za-z_][A-Za-z0-9_]*)"});
      continue;
    }
    if (!e.value.is_map()) {
      diags.push_back({e.value.loc(), base,
                       "expected a mapping with at least 'type', got " + e.value.describe()});
      n.valid = false;
      cfg.nodes.push_back(std::move(n));
      continue;
    }
    const YNode& m = e.value;
    static const std::vector<std::string> keys = {"type",   "rate",     "trigger", "inputs",
                                                  "params", "on_fault", "latency"};
    check_keys(m, base, keys, diags);
    // A misspelt key ("rat", "input") already says what is missing: the
    // checks of what it meant ("needs a rate", "not connected") stay quiet.
    std::set<std::string> misspelt;
    for (const auto& k : m.entries())
      if (std::find(keys.begin(), keys.end(), k.key) == keys.end())
        for (const auto& valid : keys)
          if (did_you_mean(k.key, {valid}) != "") misspelt.insert(valid);
    if (misspelt.count("rate") || misspelt.count("trigger")) cfg.reported.insert(base + ".rate");
    if (misspelt.count("inputs")) cfg.reported.insert(base + ".inputs");
    if (misspelt.count("params")) cfg.reported.insert(base + ".params");
    if (const YNode* t = m.find("type")) {
      n.type_loc = t->loc();
      if (!collect(diags, [&] { n.type = yaml_string(*t, base + ".type"); })) n.valid = false;
    } else {
      if (!misspelt.count("type"))
        diags.push_back(
            {e.key_loc, base + ".type", "missing 'type' (the node type, see `amflow plugins`)"});
      n.valid = false;
    }
    read_node_settings(m, base, n, diags, cfg.reported);
    read_inputs(m, base, n, diags, cfg.reported);
    cfg.nodes.push_back(std::move(n));
  }
}

void read_record(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  const YNode* rs = doc.find("record");
  if (!rs || rs->is_null()) return;
  if (!rs->is_seq()) {
    diags.push_back({rs->loc(), "record", "expected a list of 'node.output' names to record"});
    return;
  }
  for (std::size_t i = 0; i < rs->items().size(); ++i) {
    const YNode& item = rs->items()[i];
    std::smatch m;
    if (!item.is_scalar() || !std::regex_match(item.text(), m, port_ref_regex())) {
      diags.push_back({item.loc(), "record[" + std::to_string(i) + "]",
                       "expected 'node.output', got " + item.describe()});
      continue;
    }
    cfg.record.push_back({m[1], m[2], item.loc()});
  }
}

// `video: {views: [sim.scene_camera, sim.camera], status: sim.task, fps: 20,
// height: 360}`: only checked here (names against the graph, in resolve).
void read_video(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  const YNode* v = doc.find("video");
  if (!v || v->is_null()) return;
  cfg.video.loc = v->loc();
  if (!v->is_map()) {
    diags.push_back({v->loc(), "video",
                     "expected a mapping {views: [node.output, ...], status: node.output, fps, "
                     "height}"});
    return;
  }
  check_keys(*v, "video", {"views", "status", "fps", "height"}, diags);
  auto port_ref = [&](const YNode& item, const std::string& path, RecordConfig& out) {
    std::smatch m;
    if (!item.is_scalar() || !std::regex_match(item.text(), m, port_ref_regex())) {
      diags.push_back({item.loc(), path, "expected 'node.output', got " + item.describe()});
      return false;
    }
    out = {m[1], m[2], item.loc()};
    return true;
  };
  const YNode* views = v->find("views");
  if (!views || views->is_null()) {
    diags.push_back(
        {v->loc(), "video.views", "missing 'views': the image outputs to film, e.g. [sim.camera]"});
  } else if (!views->is_seq() || views->items().empty()) {
    diags.push_back(
        {views->loc(), "video.views",
         "expected a non-empty list of image outputs ('node.output'), got " + views->describe()});
  } else {
    for (std::size_t i = 0; i < views->items().size(); ++i) {
      RecordConfig r;
      if (port_ref(views->items()[i], "video.views[" + std::to_string(i) + "]", r))
        cfg.video.views.push_back(std::move(r));
    }
  }
  if (const YNode* s = v->find("status"); s && !s->is_null())
    cfg.video.has_status = port_ref(*s, "video.status", cfg.video.status);
  if (const YNode* f = v->find("fps"))
    collect(diags, [&] {
      cfg.video.fps = yaml_double(*f, "video.fps");
      if (!(cfg.video.fps >= 1.0 && cfg.video.fps <= 120.0))
        fail(f->loc(), "video.fps",
             "must be between 1 and 120 frames per second, got " + f->text());
    });
  if (const YNode* h = v->find("height"))
    collect(diags, [&] {
      const auto px = yaml_int(*h, "video.height");
      if (px < 64 || px > 2160 || px % 2 != 0)
        fail(h->loc(), "video.height",
             "must be an even number of pixels from 64 to 2160, got " + h->text());
      cfg.video.height = static_cast<int>(px);
    });
  cfg.video.present = true;
}

}  // namespace

void read_schema(const YNode& doc, PipelineConfig& cfg, std::vector<Diagnostic>& diags) {
  std::vector<Diagnostic> keys;
  check_keys(doc, "",
             {"amflow", "name", "description", "include", "plugins", "vars", "clock", "nodes",
              "record", "video", "faults", "variants"},
             keys);
  // An old 'edges:' gets read_header's explanation instead of "unknown key".
  for (auto& d : keys)
    if (d.key_path != "edges") diags.push_back(std::move(d));
  read_header(doc, cfg, diags);
  read_plugins(doc, cfg, diags);
  read_clock(doc, cfg, diags);
  read_nodes(doc, cfg, diags);
  read_record(doc, cfg, diags);
  read_video(doc, cfg, diags);
  read_faults(doc, cfg, diags);
}

}  // namespace amflow::detail
