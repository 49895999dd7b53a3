#include "amflow/framework/pipeline.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <set>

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

// ---------------------------------------------------------------- includes

namespace {

YNode load_with_includes(const fs::path& file, std::vector<fs::path>& stack, const Loc& from) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(file, ec);
  if (!fs::exists(canon)) {
    if (from.known()) fail(from, "include", "included file '" + file.string() + "' not found");
    fail(Loc{std::make_shared<const std::string>(file.string()), 0, 0}, "",
         "pipeline file not found");
  }
  if (std::find(stack.begin(), stack.end(), canon) != stack.end()) {
    std::string chain;
    for (const auto& s : stack) chain += s.filename().string() + " -> ";
    fail(from, "include", "include cycle: " + chain + canon.filename().string());
  }
  YNode doc = load_yaml_file(canon);
  if (!doc.is_map())
    fail(doc.loc(), "", "a pipeline file must be a mapping, got " + doc.describe());
  const YNode* inc = doc.find("include");
  if (!inc) return doc;
  std::vector<const YNode*> items;
  if (inc->is_scalar())
    items.push_back(inc);
  else if (inc->is_seq())
    for (const auto& i : inc->items()) items.push_back(&i);
  else
    fail(inc->loc(), "include", "expected a file name or a list of file names");
  stack.push_back(canon);
  YNode merged = YNode::map(doc.loc());
  for (const YNode* i : items) {
    const std::string& rel = yaml_string(*i, "include");
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : canon.parent_path() / rel;
    YNode sub = load_with_includes(p, stack, i->loc());
    sub.erase("include");
    merge_into(merged, sub);
  }
  stack.pop_back();
  YNode self = doc;
  self.erase("include");
  merge_into(merged, self);
  return merged;
}

// ---------------------------------------------------------------- vars

std::regex& var_regex() {
  static std::regex re(R"(\$\(([A-Za-z_][A-Za-z0-9_]*)\))");  // see protect_variables()
  return re;
}

void substitute(YNode& n, const YNode& vars, const std::string& path) {
  if (n.is_scalar()) {
    const std::string& t = n.text();
    if (t.find("$(") == std::string::npos) return;
    std::smatch m;
    // A scalar that is exactly one variable takes the variable's value (and
    // so its type: a number stays a number).
    if (std::regex_match(t, m, var_regex())) {
      const YNode* v = vars.find(m[1].str());
      if (!v)
        fail(n.loc(), path,
             "unknown variable '${" + m[1].str() + "}'" + did_you_mean(m[1].str(), vars.keys()) +
                 "; defined: " + (vars.keys().empty() ? "(none)" : join(vars.keys())));
      const Loc keep = n.loc();
      n = *v;
      n.set_loc(keep);
      return;
    }
    std::string out;
    auto begin = t.cbegin();
    for (std::sregex_iterator it(t.begin(), t.end(), var_regex()), end; it != end; ++it) {
      const auto& mm = *it;
      out.append(begin, mm[0].first);
      const YNode* v = vars.find(mm[1].str());
      if (!v || !v->is_scalar())
        fail(n.loc(), path,
             "unknown variable '${" + mm[1].str() + "}'" + did_you_mean(mm[1].str(), vars.keys()) +
                 "; defined: " + (vars.keys().empty() ? "(none)" : join(vars.keys())));
      out += v->text();
      begin = mm[0].second;
    }
    out.append(begin, t.cend());
    n.set_text(out);
    return;
  }
  if (n.is_map())
    for (auto& e : n.entries())
      substitute(e.value, vars, path.empty() ? e.key : path + "." + e.key);
  if (n.is_seq())
    for (std::size_t i = 0; i < n.items().size(); ++i)
      substitute(n.items()[i], vars, path + "[" + std::to_string(i) + "]");
}

// ---------------------------------------------------------------- schema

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

bool is_identifier(const std::string& s) {
  static const std::regex re(R"([A-Za-z_][A-Za-z0-9_]*)");
  return std::regex_match(s, re);
}

template <class F>
void collect(std::vector<Diagnostic>& diags, F&& f) {
  try {
    f();
  } catch (const ConfigurationError& e) {
    diags.insert(diags.end(), e.diagnostics().begin(), e.diagnostics().end());
  }
}

}  // namespace

void apply_set(YNode& root, const std::string& path, YNode value, const Loc& loc) {
  if (path.empty()) fail(loc, "", "empty key path");
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (true) {
    const auto dot = path.find('.', pos);
    parts.push_back(path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos));
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  YNode* cur = &root;
  std::string walked;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& k = parts[i];
    if (k.empty()) fail(loc, path, "empty component in key path '" + path + "'");
    const bool last = i + 1 == parts.size();
    const std::string here = walked.empty() ? k : walked + "." + k;
    if (cur->is_seq()) {
      std::size_t idx = 0;
      const auto r = std::from_chars(k.data(), k.data() + k.size(), idx);
      if (r.ec != std::errc() || r.ptr != k.data() + k.size() || idx >= cur->items().size())
        fail(loc, path,
             "'" + (walked.empty() ? std::string("(root)") : walked) + "' is a list of " +
                 std::to_string(cur->items().size()) + " items; '" + k + "' is not a valid index");
      if (last) {
        cur->items()[idx] = std::move(value);
        return;
      }
      cur = &cur->items()[idx];
    } else {
      if (!cur->is_map() && !cur->is_null())
        fail(loc, path, "'" + walked + "' is " + cur->describe() + ", not a mapping");
      if (cur->is_null()) *cur = YNode::map(loc);
      YNode* next = cur->find(k);
      if (last) {
        cur->set(k, loc, std::move(value));
        return;
      }
      if (!next) {
        // Containers that may legitimately be absent are created; anything
        // else is a typo in the path (a node or key that does not exist).
        static const std::set<std::string> creatable = {"params", "vars", "clock", "variants"};
        if (!creatable.count(k)) {
          const auto keys = cur->keys();
          fail(loc, path,
               "no key '" + k + "' under '" + (walked.empty() ? "(root)" : walked) + "'" +
                   did_you_mean(k, keys) +
                   "; existing keys: " + (keys.empty() ? "(none)" : join(keys)));
        }
        next = &cur->set(k, loc, YNode::map(loc));
      }
      cur = next;
    }
    walked = here;
  }
}

PipelineConfig load_pipeline(const fs::path& file, const LoadOptions& opts) {
  std::vector<fs::path> stack;
  PipelineConfig cfg;
  std::error_code ec;
  cfg.file = fs::weakly_canonical(file, ec);
  if (cfg.file.empty()) cfg.file = file;
  YNode doc = load_with_includes(file, stack, Loc{});
  std::vector<Diagnostic> diags;

  // Variants first (they are part of the pipeline), then the command line.
  if (const YNode* vs = doc.find("variants")) {
    if (!vs->is_map()) {
      diags.push_back({vs->loc(), "variants", "expected a mapping of variant names to overrides"});
    } else {
      for (const auto& v : vs->entries()) {
        VariantConfig vc;
        vc.name = v.key;
        vc.loc = v.key_loc;
        if (!v.value.is_map()) {
          diags.push_back({v.value.loc(), "variants." + v.key,
                           "expected a mapping of key paths to values, e.g. "
                           "{nodes.controller.type: ik_controller}"});
          continue;
        }
        for (const auto& s : v.value.entries()) {
          vc.sets.emplace_back(s.key, s.value);
          vc.set_locs.push_back(s.key_loc);
        }
        cfg.variants.push_back(std::move(vc));
      }
    }
  }
  if (!opts.variant.empty()) {
    const VariantConfig* found = nullptr;
    std::vector<std::string> names;
    for (const auto& v : cfg.variants) {
      names.push_back(v.name);
      if (v.name == opts.variant) found = &v;
    }
    if (!found)
      throw ConfigurationError(Loc{std::make_shared<const std::string>("--variant"), 0, 0}, "",
                               "unknown variant '" + opts.variant + "'" +
                                   did_you_mean(opts.variant, names) +
                                   "; defined: " + (names.empty() ? "(none)" : join(names)));
    for (std::size_t i = 0; i < found->sets.size(); ++i)
      collect(diags, [&] {
        apply_set(doc, found->sets[i].first, found->sets[i].second, found->set_locs[i]);
      });
    cfg.variant = opts.variant;
  } else {
    // Even when not applied, every variant's paths must be valid.
    for (const auto& v : cfg.variants) {
      YNode scratch = doc;
      for (std::size_t i = 0; i < v.sets.size(); ++i)
        collect(diags,
                [&] { apply_set(scratch, v.sets[i].first, v.sets[i].second, v.set_locs[i]); });
    }
  }
  for (const auto& s : opts.sets) {
    const auto origin = std::make_shared<const std::string>("--set " + s);
    const Loc loc{origin, 0, 0};
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      diags.push_back({loc, "", "expected KEY=VALUE (e.g. nodes.controller.params.horizon=30)"});
      continue;
    }
    collect(diags, [&] {
      YNode v = load_yaml_string(s.substr(eq + 1), "--set " + s);
      auto set_loc = [&](auto&& self, YNode& n) -> void {
        n.set_loc(loc);
        for (auto& e : n.entries()) {
          e.key_loc = loc;
          self(self, e.value);
        }
        for (auto& i : n.items()) self(self, i);
      };
      set_loc(set_loc, v);
      if (v.is_null()) v = YNode::scalar("", loc);
      apply_set(doc, s.substr(0, eq), std::move(v), loc);
    });
  }
  if (!diags.empty()) throw ConfigurationError(diags);

  // Variables.
  YNode vars = YNode::map(doc.loc());
  if (const YNode* v = doc.find("vars")) {
    if (!v->is_map())
      throw ConfigurationError(v->loc(), "vars", "expected a mapping of names to values");
    vars = *v;
    for (const auto& e : vars.entries())
      if (!is_identifier(e.key))
        diags.push_back({e.key_loc, "vars." + e.key,
                         "variable names are identifiers ([A-Za-z_][A-Za-z0-9_]*)"});
  }
  for (auto& e : doc.entries())
    if (e.key != "vars" && e.key != "variants")
      collect(diags, [&] { substitute(e.value, vars, e.key); });
  if (!diags.empty()) throw ConfigurationError(diags);

  // Schema.
  check_keys(doc, "",
             {"amflow", "name", "description", "include", "plugins", "vars", "clock", "nodes",
              "edges", "record", "variants"},
             diags);
  if (const YNode* v = doc.find("amflow")) {
    collect(diags, [&] {
      const auto ver = yaml_int(*v, "amflow");
      if (ver != 1)
        fail(v->loc(), "amflow",
             "unsupported schema version " + std::to_string(ver) + "; this amflow reads version 1");
    });
  } else {
    diags.push_back(
        {doc.loc(), "amflow", "missing 'amflow: 1' (the schema version) at the top of the file"});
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

  if (const YNode* v = doc.find("plugins")) {
    if (!v->is_seq()) {
      diags.push_back({v->loc(), "plugins",
                       "expected a list of plugin names, e.g. [sim_mujoco, controller_wbmpc]"});
    } else {
      for (std::size_t i = 0; i < v->items().size(); ++i)
        collect(diags, [&] {
          const auto& item = v->items()[i];
          cfg.plugins.emplace_back(yaml_string(item, "plugins[" + std::to_string(i) + "]"),
                                   item.loc());
        });
    }
  }

  cfg.clock.loc = doc.loc();
  if (const YNode* c = doc.find("clock")) {
    cfg.clock.loc = c->loc();
    if (!c->is_map()) {
      diags.push_back({c->loc(), "clock", "expected a mapping {mode, duration, seed}"});
    } else {
      check_keys(*c, "clock", {"mode", "duration", "seed"}, diags);
      if (const YNode* m = c->find("mode"))
        collect(diags, [&] {
          const auto& s = yaml_string(*m, "clock.mode");
          if (s == "sim")
            cfg.clock.mode = ClockMode::kSim;
          else if (s == "realtime")
            cfg.clock.mode = ClockMode::kRealtime;
          else
            fail(m->loc(), "clock.mode", "unknown mode '" + s + "'; valid: sim, realtime");
        });
      if (const YNode* d = c->find("duration"))
        collect(diags, [&] {
          cfg.clock.duration = yaml_double(*d, "clock.duration");
          if (!(cfg.clock.duration > 0) || !std::isfinite(cfg.clock.duration))
            fail(d->loc(), "clock.duration",
                 "must be a positive number of seconds, got " + d->text());
        });
      if (const YNode* s = c->find("seed"))
        collect(diags, [&] {
          const auto v = yaml_int(*s, "clock.seed");
          if (v < 0) fail(s->loc(), "clock.seed", "must be a non-negative integer");
          cfg.clock.seed = static_cast<std::uint64_t>(v);
        });
    }
  }
  if (opts.seed) cfg.clock.seed = *opts.seed;

  if (const YNode* ns = doc.find("nodes")) {
    if (!ns->is_map()) {
      diags.push_back({ns->loc(), "nodes", "expected a mapping of node names to node definitions"});
    } else {
      for (const auto& e : ns->entries()) {
        const std::string base = "nodes." + e.key;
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
          continue;
        }
        const YNode& m = e.value;
        check_keys(m, base, {"type", "rate", "trigger", "params", "on_fault", "latency"}, diags);
        if (const YNode* t = m.find("type")) {
          collect(diags, [&] { n.type = yaml_string(*t, base + ".type"); });
          n.type_loc = t->loc();
        } else {
          diags.push_back(
              {e.key_loc, base + ".type", "missing 'type' (the node type, see `amflow plugins`)"});
        }
        if (const YNode* r = m.find("rate")) {
          n.rate_loc = r->loc();
          collect(diags, [&] {
            const double hz = yaml_double(*r, base + ".rate");
            if (!(hz > 0) || hz > 1e6 || !std::isfinite(hz))
              fail(r->loc(), base + ".rate", "rate must be in (0, 1e6] Hz, got " + r->text());
            n.rate = hz;
          });
        }
        if (const YNode* t = m.find("trigger")) {
          n.trigger_loc = t->loc();
          collect(diags, [&] { n.trigger = yaml_string(*t, base + ".trigger"); });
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
                   "unknown policy '" + s + "'" +
                       did_you_mean(s, {"stop", "hold_last", "disable"}) +
                       "; valid: stop, hold_last, disable");
          });
        }
        if (const YNode* l = m.find("latency")) {
          n.latency_loc = l->loc();
          collect(diags, [&] {
            n.latency = yaml_double(*l, base + ".latency");
            if (!(n.latency >= 0) || !std::isfinite(n.latency))
              fail(l->loc(), base + ".latency", "latency must be a non-negative number of seconds");
          });
        }
        if (const YNode* p = m.find("params")) {
          if (p->is_map())
            n.params = *p;
          else if (!p->is_null())
            diags.push_back(
                {p->loc(), base + ".params", "expected a mapping of parameter names to values"});
        }
        cfg.nodes.push_back(std::move(n));
      }
    }
  } else {
    diags.push_back({doc.loc(), "nodes", "missing 'nodes' (a pipeline needs at least one node)"});
  }

  static const std::regex edge_re(
      R"(^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*->\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*$)");
  if (const YNode* es = doc.find("edges")) {
    if (!es->is_seq() && !es->is_null()) {
      diags.push_back(
          {es->loc(), "edges", "expected a list of 'node.output -> node.input' strings"});
    } else {
      for (std::size_t i = 0; i < es->items().size(); ++i) {
        const YNode& item = es->items()[i];
        const std::string path = "edges[" + std::to_string(i) + "]";
        std::smatch m;
        if (!item.is_scalar() || !std::regex_match(item.text(), m, edge_re)) {
          diags.push_back(
              {item.loc(), path, "expected 'node.output -> node.input', got " + item.describe()});
          continue;
        }
        cfg.edges.push_back({m[1], m[2], m[3], m[4], item.loc()});
      }
    }
  }
  static const std::regex port_re(R"(^\s*([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\s*$)");
  if (const YNode* rs = doc.find("record")) {
    if (!rs->is_seq()) {
      diags.push_back({rs->loc(), "record", "expected a list of 'node.output' names to record"});
    } else {
      for (std::size_t i = 0; i < rs->items().size(); ++i) {
        const YNode& item = rs->items()[i];
        std::smatch m;
        if (!item.is_scalar() || !std::regex_match(item.text(), m, port_re)) {
          diags.push_back({item.loc(), "record[" + std::to_string(i) + "]",
                           "expected 'node.output', got " + item.describe()});
          continue;
        }
        cfg.record.push_back({m[1], m[2], item.loc()});
      }
    }
  }
  if (!diags.empty()) throw ConfigurationError(diags);
  cfg.tree = std::move(doc);
  return cfg;
}

}  // namespace amflow
