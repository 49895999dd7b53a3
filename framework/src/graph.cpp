#include "amflow/framework/graph.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <sstream>

namespace amflow {

int ResolvedGraph::find_node(const std::string& name) const {
  for (std::size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].config->name == name) return static_cast<int>(i);
  return -1;
}

namespace {

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  // Keep it visibly a float in YAML ("2" would read back as an int).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string range_text(const ParamSpec& s) {
  const bool lo = std::isfinite(s.min), hi = std::isfinite(s.max);
  if (lo && hi) return "[" + fmt_double(s.min) + ", " + fmt_double(s.max) + "]";
  if (lo) return ">= " + fmt_double(s.min);
  if (hi) return "<= " + fmt_double(s.max);
  return "";
}

void check_range(const ParamSpec& s, double v, const YNode& n, const std::string& path) {
  if (v < s.min || v > s.max)
    throw ConfigurationError(n.loc(), path,
                             "value " + fmt_double(v) + " is out of range " + range_text(s) +
                                 (s.unit.empty() ? "" : " " + s.unit));
}

int port_index(const std::vector<PortSpec>& ports, const std::string& name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> port_names(const std::vector<PortSpec>& ports) {
  std::vector<std::string> n;
  for (const auto& p : ports) n.push_back(p.name + " (" + std::string(p.type->name) + ")");
  return n;
}
std::vector<std::string> bare_names(const std::vector<PortSpec>& ports) {
  std::vector<std::string> n;
  for (const auto& p : ports) n.push_back(p.name);
  return n;
}

}  // namespace

std::string param_to_string(const ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return fmt_double(d); }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const std::vector<double>& l) const {
      std::string s = "[";
      for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", " : "") + fmt_double(l[i]);
      return s + "]";
    }
  };
  return std::visit(V{}, v);
}

ParamValue convert_param(const ParamSpec& s, const YNode& n, const std::string& path) {
  switch (s.type) {
    case ParamType::kBool:
      return yaml_bool(n, path);
    case ParamType::kInt: {
      const auto v = yaml_int(n, path);
      check_range(s, static_cast<double>(v), n, path);
      return v;
    }
    case ParamType::kDouble: {
      const double v = yaml_double(n, path);
      check_range(s, v, n, path);
      return v;
    }
    case ParamType::kString: {
      const std::string& v = yaml_string(n, path);
      if (!s.choices.empty() && std::find(s.choices.begin(), s.choices.end(), v) == s.choices.end())
        throw ConfigurationError(n.loc(), path,
                                 "'" + v + "' is not a valid choice" + did_you_mean(v, s.choices) +
                                     "; valid: " + join(s.choices));
      return v;
    }
    case ParamType::kDoubleList: {
      if (!n.is_seq())
        throw ConfigurationError(n.loc(), path, "expected a list of numbers, got " + n.describe());
      std::vector<double> out;
      for (std::size_t i = 0; i < n.items().size(); ++i) {
        const std::string ip = path + "[" + std::to_string(i) + "]";
        const double v = yaml_double(n.items()[i], ip);
        check_range(s, v, n.items()[i], ip);
        out.push_back(v);
      }
      if (s.list_size >= 0 && static_cast<std::int64_t>(out.size()) != s.list_size)
        throw ConfigurationError(n.loc(), path,
                                 "expected " + std::to_string(s.list_size) + " numbers, got " +
                                     std::to_string(out.size()));
      return out;
    }
  }
  return {};
}

ResolvedGraph resolve_graph(const PipelineConfig& cfg, PluginRegistry& registry) {
  std::vector<Diagnostic> diags;
  auto collect = [&](auto&& f) {
    try {
      f();
    } catch (const ConfigurationError& e) {
      diags.insert(diags.end(), e.diagnostics().begin(), e.diagnostics().end());
    }
  };

  bool plugin_failed = false;
  for (const auto& [name, loc] : cfg.plugins) {
    try {
      registry.load(name, cfg.file.parent_path());
    } catch (const PluginError& e) {
      diags.push_back({loc, "plugins", e.what()});
      plugin_failed = true;
    }
  }

  ResolvedGraph g;
  g.pipeline = &cfg;
  for (const auto& n : cfg.nodes) {
    ResolvedNode r;
    r.config = &n;
    const std::string base = "nodes." + n.name;
    r.type = registry.find_type(n.type);
    if (!r.type) {
      // After a plugin failed to load, unknown types are its consequence.
      if (!n.type.empty() && !plugin_failed) {
        const auto known = registry.type_names();
        diags.push_back({n.type_loc, base + ".type",
                         "unknown node type '" + n.type + "'" + did_you_mean(n.type, known) +
                             "; known: " + (known.empty() ? "(none)" : join(known)) +
                             " (node types come from the plugins listed under 'plugins:')"});
      }
      g.nodes.push_back(std::move(r));
      continue;
    }
    const NodeSpec& spec = r.type->spec;
    // Parameters: unknown names are errors; every declared one gets a value.
    std::vector<std::string> known;
    for (const auto& p : spec.params()) known.push_back(p.name);
    for (const auto& e : n.params.entries()) {
      const ParamSpec* ps = nullptr;
      for (const auto& p : spec.params())
        if (p.name == e.key) ps = &p;
      const std::string path = base + ".params." + e.key;
      if (!ps) {
        diags.push_back({e.key_loc, path,
                         "unknown parameter '" + e.key + "' for node type '" + n.type + "'" +
                             did_you_mean(e.key, known) +
                             "; valid: " + (known.empty() ? "(none)" : join(known))});
        continue;
      }
      collect([&] {
        r.params[e.key] = convert_param(*ps, e.value, path);
        r.param_locs[e.key] = e.value.loc();
      });
    }
    for (const auto& p : spec.params()) {
      if (r.params.count(p.name) || n.params.find(p.name)) continue;
      if (p.default_value)
        r.params[p.name] = *p.default_value;
      else
        diags.push_back(
            {n.loc, base + ".params." + p.name,
             "missing required parameter '" + p.name + "' (" + to_string(p.type) + "): " + p.doc});
    }
    // Activation.
    if (!n.trigger.empty()) {
      r.trigger_input = port_index(spec.inputs(), n.trigger);
      if (r.trigger_input < 0)
        diags.push_back({n.trigger_loc, base + ".trigger",
                         "trigger '" + n.trigger + "' is not an input of '" + n.type + "'" +
                             did_you_mean(n.trigger, bare_names(spec.inputs())) + "; inputs: " +
                             (spec.inputs().empty() ? "(none)" : join(bare_names(spec.inputs())))});
      if (n.rate)
        diags.push_back({n.rate_loc, base + ".rate", "give either 'rate' or 'trigger', not both"});
    } else if (n.rate) {
      r.rate = *n.rate;
    } else if (spec.default_rate() > 0) {
      r.rate = spec.default_rate();
    } else {
      diags.push_back(
          {n.loc, base,
           "node '" + n.name + "' needs a 'rate' (Hz) or a 'trigger' (one of its inputs)"});
    }
    if (n.latency >= cfg.clock.duration)
      diags.push_back(
          {n.latency_loc, base + ".latency", "latency must be shorter than the run's duration"});
    g.nodes.push_back(std::move(r));
  }

  // Edges.
  std::map<std::pair<int, int>, const EdgeConfig*> fed;
  for (const auto& e : cfg.edges) {
    ResolvedEdge re;
    re.config = &e;
    re.from_node = g.find_node(e.from_node);
    re.to_node = g.find_node(e.to_node);
    bool ok = true;
    for (auto [idx, nm] :
         {std::pair{re.from_node, e.from_node}, std::pair{re.to_node, e.to_node}}) {
      if (idx < 0) {
        diags.push_back({e.loc, "edges",
                         "edge '" + e.text() + "': no node named '" + nm + "'" +
                             did_you_mean(nm, cfg.node_names()) +
                             "; nodes: " + join(cfg.node_names())});
        ok = false;
      } else if (!g.nodes[static_cast<std::size_t>(idx)].type) {
        ok = false;  // already reported
      }
    }
    if (!ok) continue;
    const NodeSpec& fs = g.nodes[static_cast<std::size_t>(re.from_node)].type->spec;
    const NodeSpec& ts = g.nodes[static_cast<std::size_t>(re.to_node)].type->spec;
    re.from_port = port_index(fs.outputs(), e.from_port);
    re.to_port = port_index(ts.inputs(), e.to_port);
    if (re.from_port < 0) {
      diags.push_back(
          {e.loc, "edges",
           "edge '" + e.text() + "': node '" + e.from_node + "' (" +
               g.nodes[re.from_node].config->type + ") has no output '" + e.from_port + "'" +
               did_you_mean(e.from_port, bare_names(fs.outputs())) +
               "; outputs: " + (fs.outputs().empty() ? "(none)" : join(port_names(fs.outputs())))});
      ok = false;
    }
    if (re.to_port < 0) {
      diags.push_back({e.loc, "edges",
                       "edge '" + e.text() + "': node '" + e.to_node + "' (" +
                           g.nodes[re.to_node].config->type + ") has no input '" + e.to_port + "'" +
                           did_you_mean(e.to_port, bare_names(ts.inputs())) + "; inputs: " +
                           (ts.inputs().empty() ? "(none)" : join(port_names(ts.inputs())))});
      ok = false;
    }
    if (!ok) continue;
    const MessageType* ft = fs.outputs()[re.from_port].type;
    const MessageType* tt = ts.inputs()[re.to_port].type;
    if (ft->name != tt->name) {
      diags.push_back({e.loc, "edges",
                       "edge '" + e.text() + "': type mismatch: output '" + e.from_node + "." +
                           e.from_port + "' sends " + std::string(ft->name) + " but input '" +
                           e.to_node + "." + e.to_port + "' expects " + std::string(tt->name)});
      continue;
    }
    if (ft->fingerprint != tt->fingerprint) {
      diags.push_back({e.loc, "edges",
                       "edge '" + e.text() + "': both ends use " + std::string(ft->name) +
                           " but with different layouts (" + std::to_string(ft->size) + " vs " +
                           std::to_string(tt->size) +
                           " bytes): the plugins were built against different SDK versions"});
      continue;
    }
    const auto key = std::make_pair(re.to_node, re.to_port);
    if (const auto it = fed.find(key); it != fed.end()) {
      diags.push_back({e.loc, "edges",
                       "input '" + e.to_node + "." + e.to_port + "' is connected twice: by '" +
                           it->second->text() + "' (" + it->second->loc.str() + ") and by '" +
                           e.text() + "'; an input takes one edge"});
      continue;
    }
    fed[key] = &e;
    g.edges.push_back(re);
  }
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const auto& r = g.nodes[i];
    if (!r.type) continue;
    const auto& ins = r.type->spec.inputs();
    for (std::size_t p = 0; p < ins.size(); ++p) {
      if (ins[p].options.required && !fed.count({static_cast<int>(i), static_cast<int>(p)}))
        diags.push_back({r.config->loc, "nodes." + r.config->name,
                         "required input '" + r.config->name + "." + ins[p].name + "' (" +
                             std::string(ins[p].type->name) +
                             ") is not connected; add an edge 'producer.output -> " +
                             r.config->name + "." + ins[p].name + "'"});
    }
  }

  // Record.
  for (const auto& rc : cfg.record) {
    const int ni = g.find_node(rc.node);
    if (ni < 0) {
      diags.push_back(
          {rc.loc, "record",
           "no node named '" + rc.node + "'" + did_you_mean(rc.node, cfg.node_names())});
      continue;
    }
    if (!g.nodes[ni].type) continue;
    const auto& outs = g.nodes[ni].type->spec.outputs();
    const int pi = port_index(outs, rc.port);
    if (pi < 0) {
      diags.push_back({rc.loc, "record",
                       "node '" + rc.node + "' has no output '" + rc.port + "'" +
                           did_you_mean(rc.port, bare_names(outs)) +
                           "; outputs: " + (outs.empty() ? "(none)" : join(bare_names(outs)))});
      continue;
    }
    g.record.push_back({ni, pi, rc.node + "." + rc.port});
  }
  if (!diags.empty()) throw ConfigurationError(diags);

  // Execution order and algebraic loops, over feedthrough edges only.
  const std::size_t n = g.nodes.size();
  std::vector<std::vector<std::pair<int, const ResolvedEdge*>>> adj(n);
  std::vector<int> indeg(n, 0);
  for (const auto& e : g.edges) {
    const auto& in = g.nodes[e.to_node].type->spec.inputs()[e.to_port];
    if (!in.options.feedthrough || e.from_node == e.to_node) {
      if (e.from_node == e.to_node && in.options.feedthrough) {
        throw ConfigurationError(
            e.config->loc, "edges",
            "algebraic loop: '" + e.config->text() + "' feeds a node's own feedthrough input");
      }
      continue;
    }
    adj[e.from_node].push_back({e.to_node, &e});
    ++indeg[e.to_node];
  }
  std::vector<bool> done(n, false);
  for (std::size_t k = 0; k < n; ++k) {
    int pick = -1;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && indeg[i] == 0) {
        pick = static_cast<int>(i);
        break;
      }
    if (pick < 0) break;
    done[pick] = true;
    g.order.push_back(pick);
    for (auto [to, e] : adj[pick]) --indeg[to];
  }
  if (g.order.size() != n) {
    // Find one cycle among the remaining nodes and print it.
    std::vector<int> state(n, 0), parent_edge_node(n, -1);
    std::vector<const ResolvedEdge*> via(n, nullptr);
    std::vector<const ResolvedEdge*> cycle;
    std::function<bool(int)> dfs = [&](int u) {
      state[u] = 1;
      for (auto [v, e] : adj[u]) {
        if (done[v]) continue;
        if (state[v] == 1) {
          cycle.push_back(e);
          for (int w = u; w != v; w = parent_edge_node[w]) cycle.push_back(via[w]);
          std::reverse(cycle.begin(), cycle.end());
          return true;
        }
        if (state[v] == 0) {
          parent_edge_node[v] = u;
          via[v] = e;
          if (dfs(v)) return true;
        }
      }
      state[u] = 2;
      return false;
    };
    for (std::size_t i = 0; i < n && cycle.empty(); ++i)
      if (!done[i] && state[i] == 0) dfs(static_cast<int>(i));
    std::string path;
    for (const auto* e : cycle)
      path += "\n    " + e->config->text() + "   (" + e->config->loc.str() + ")";
    throw ConfigurationError(
        cycle.empty() ? Loc{} : cycle.front()->config->loc, "edges",
        "algebraic loop: these edges all feed direct-feedthrough inputs, so no node "
        "can run first:" +
            path +
            "\n  break it with a node whose input is not feedthrough (a delay, or a "
            "simulator's command input)");
  }
  return g;
}

YNode resolved_document(const ResolvedGraph& g) {
  const PipelineConfig& c = *g.pipeline;
  const Loc none;
  auto S = [&](const std::string& s) { return YNode::scalar(s, none); };
  YNode doc = YNode::map(none);
  doc.set("amflow", none, S("1"));
  doc.set("name", none, S(c.name));
  if (!c.description.empty()) doc.set("description", none, S(c.description));
  if (!c.variant.empty()) doc.set("variant", none, S(c.variant));
  YNode plugins = YNode::seq(none);
  for (const auto& p : c.plugins) plugins.items().push_back(S(p.first));
  doc.set("plugins", none, plugins);
  YNode clock = YNode::map(none);
  clock.set("mode", none, S(to_string(c.clock.mode)));
  clock.set("duration", none, S(fmt_double(c.clock.duration)));
  clock.set("seed", none, S(std::to_string(c.clock.seed)));
  doc.set("clock", none, clock);
  YNode nodes = YNode::map(none);
  for (const auto& r : g.nodes) {
    YNode n = YNode::map(none);
    n.set("type", none, S(r.config->type));
    if (r.trigger_input >= 0)
      n.set("trigger", none, S(r.config->trigger));
    else
      n.set("rate", none, S(fmt_double(r.rate)));
    if (r.config->latency > 0) n.set("latency", none, S(fmt_double(r.config->latency)));
    n.set("on_fault", none, S(to_string(r.config->on_fault)));
    YNode params = YNode::map(none);
    for (const auto& spec : r.type->spec.params()) {
      const std::string& k = spec.name;
      const ParamValue& v = r.params.at(k);
      if (const auto* l = std::get_if<std::vector<double>>(&v)) {
        YNode s = YNode::seq(none);
        for (double d : *l) s.items().push_back(S(fmt_double(d)));
        params.set(k, none, s);
      } else if (const auto* str = std::get_if<std::string>(&v)) {
        params.set(k, none, YNode::scalar(*str, none, true));
      } else {
        params.set(k, none, S(param_to_string(v)));
      }
    }
    n.set("params", none, params);
    nodes.set(r.config->name, none, n);
  }
  doc.set("nodes", none, nodes);
  YNode edges = YNode::seq(none);
  for (const auto& e : g.edges) edges.items().push_back(S(e.config->text()));
  doc.set("edges", none, edges);
  if (!g.record.empty()) {
    YNode rec = YNode::seq(none);
    for (const auto& r : g.record) rec.items().push_back(S(r.topic));
    doc.set("record", none, rec);
  }
  return doc;
}

std::string to_dot(const ResolvedGraph& g) {
  std::ostringstream os;
  os << "digraph \"" << g.pipeline->name
     << "\" {\n  rankdir=LR;\n  node [shape=record, fontname=\"Helvetica\"];\n";
  for (const auto& r : g.nodes) {
    const auto& s = r.type->spec;
    os << "  \"" << r.config->name << "\" [label=\"{{";
    for (std::size_t i = 0; i < s.inputs().size(); ++i)
      os << (i ? "|" : "") << "<i_" << s.inputs()[i].name << "> " << s.inputs()[i].name;
    os << "}|" << r.config->name << "\\n(" << r.config->type << ", "
       << (r.trigger_input >= 0 ? "on " + r.config->trigger : fmt_double(r.rate) + " Hz") << ")|{";
    for (std::size_t i = 0; i < s.outputs().size(); ++i)
      os << (i ? "|" : "") << "<o_" << s.outputs()[i].name << "> " << s.outputs()[i].name;
    os << "}}\"];\n";
  }
  for (const auto& e : g.edges) {
    const auto& in = g.nodes[e.to_node].type->spec.inputs()[e.to_port];
    const auto& out = g.nodes[e.from_node].type->spec.outputs()[e.from_port];
    os << "  \"" << e.config->from_node << "\":o_" << e.config->from_port << " -> \""
       << e.config->to_node << "\":i_" << e.config->to_port << " [label=\"" << out.type->name
       << "\"" << (in.options.feedthrough ? "" : ", style=dashed") << "];\n";
  }
  os << "}\n";
  return os.str();
}

}  // namespace amflow
