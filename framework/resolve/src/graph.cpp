// Resolution of a pipeline against its plugins: node types, parameters,
// activation, inputs, recorded outputs; then the execution order. Each step
// collects its errors and skips what an earlier error already explains.
#include "amflow/framework/graph.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include "amflow/framework/plugin_index.hpp"
#include "amflow/msgs/image.hpp"
#include "amflow/msgs/task_status.hpp"
#include "graph_internal.hpp"

namespace amflow {

int ResolvedGraph::find_node(const std::string& name) const {
  for (std::size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].config->name == name) return static_cast<int>(i);
  return -1;
}

std::string ResolvedGraph::edge_text(const ResolvedEdge& e) const {
  return e.input->from_node + "." + e.input->from_port + " -> " + nodes[e.to_node].config->name +
         "." + e.input->port;
}

std::string ResolvedGraph::edge_key(const ResolvedEdge& e) const {
  return "nodes." + nodes[e.to_node].config->name + ".inputs." + e.input->port;
}

using detail::bare_names;
using detail::port_index;
using detail::port_names;

namespace {

bool same_loc(const Loc& a, const Loc& b) {
  if (a.line != b.line || a.column != b.column) return false;
  if (!a.file || !b.file) return a.file == b.file;
  return a.file == b.file || *a.file == *b.file;
}

/// The type change a node's entry was inherited through, if the entry still
/// holds the value it had before the change (no later layer set it again).
const TypeChange* inherited_through(const PipelineConfig& cfg, const std::string& node,
                                    const std::string& section, const std::string& key,
                                    const Loc& value_loc) {
  for (auto it = cfg.type_changes.rbegin(); it != cfg.type_changes.rend(); ++it) {
    if (it->node != node) continue;
    for (const auto& e : it->inherited)
      if (e.section == section && e.key == key && same_loc(e.loc, value_loc)) return &*it;
  }
  return nullptr;
}

Diagnostic drop_note(const TypeChange& c, const std::string& path, const std::string& what,
                     const Loc& loc) {
  // A variant's name carries its location, a --set is its own; a file's
  // layer gets the place of the new type.
  const bool located = c.layer.rfind("variant", 0) == 0 || c.layer.rfind("--set", 0) == 0;
  return {loc, path,
          what + " of '" + c.old_type + "' dropped: " + c.layer +
              (located ? "" : " (" + c.loc.str() + ")") + " changed the node's type to '" +
              c.new_type + "', which does not declare it"};
}

struct Resolver {
  const PipelineConfig& cfg;
  const PluginRegistry& registry;
  std::vector<Diagnostic>& diags;
  bool plugins_failed;
  ResolvedGraph g;

  void error(const Loc& loc, const std::string& path, const std::string& msg) {
    diags.push_back({loc, path, msg});
  }

  void node_type(ResolvedNode& r) {
    const NodeConfig& n = *r.config;
    if (!n.valid) return;
    r.type = registry.find_type(n.type);
    // After a plugin failed to load, unknown types are its consequence.
    if (r.type || n.type.empty() || plugins_failed) return;
    // Those of every plugin on the search path, from its index: the plugins
    // that do not have the type were not loaded to find that out.
    const auto known = registry.known_type_names();
    error(n.type_loc, "nodes." + n.name + ".type",
          "unknown node type '" + n.type + "'" + did_you_mean(n.type, known) +
              "; known: " + (known.empty() ? "(none)" : join(known)) +
              " (node types come from the plugins under 'plugins:' and on the search path)");
  }

  void params(ResolvedNode& r) {
    const NodeConfig& n = *r.config;
    const NodeSpec& spec = r.type->spec;
    const std::string base = "nodes." + n.name;
    std::vector<std::string> known;
    for (const auto& p : spec.params()) known.push_back(p.name);
    for (const auto& e : n.params.entries()) {
      const std::string path = base + ".params." + e.key;
      if (cfg.already_reported(path)) continue;
      const auto ps = std::find_if(spec.params().begin(), spec.params().end(),
                                   [&](const ParamSpec& p) { return p.name == e.key; });
      if (ps == spec.params().end()) {
        if (const TypeChange* c = inherited_through(cfg, n.name, "params", e.key, e.value.loc())) {
          g.notes.push_back(drop_note(*c, path, "parameter '" + e.key + "'", e.value.loc()));
          continue;
        }
        error(e.key_loc, path,
              "unknown parameter '" + e.key + "' for node type '" + n.type + "'" +
                  did_you_mean(e.key, known) +
                  "; valid: " + (known.empty() ? "(none)" : join(known)));
        continue;
      }
      detail::collect(diags, [&] {
        r.params[e.key] = convert_param(*ps, e.value, path);
        r.param_locs[e.key] = e.value.loc();
      });
    }
    for (const auto& p : spec.params()) {
      if (r.params.count(p.name) || n.params.find(p.name)) continue;
      if (cfg.already_reported(base + ".params." + p.name)) continue;
      if (p.default_value)
        r.params[p.name] = *p.default_value;
      else
        error(n.loc, base + ".params." + p.name,
              "missing required parameter '" + p.name + "' (" + to_string(p.type) + "): " + p.doc);
    }
  }

  void activation(ResolvedNode& r) {
    const NodeConfig& n = *r.config;
    const NodeSpec& spec = r.type->spec;
    const std::string base = "nodes." + n.name;
    if (!n.trigger.empty()) {
      r.trigger_input = port_index(spec.inputs(), n.trigger);
      if (r.trigger_input < 0)
        error(n.trigger_loc, base + ".trigger",
              "trigger '" + n.trigger + "' is not an input of '" + n.type + "'" +
                  did_you_mean(n.trigger, bare_names(spec.inputs())) + "; inputs: " +
                  (spec.inputs().empty() ? "(none)" : join(bare_names(spec.inputs()))));
      if (n.rate) error(n.rate_loc, base + ".rate", "give either 'rate' or 'trigger', not both");
    } else if (n.rate) {
      r.rate = *n.rate;
    } else if (spec.default_rate() > 0) {
      r.rate = spec.default_rate();
    } else if (!cfg.already_reported(base + ".rate")) {
      error(n.loc, base,
            "node '" + n.name + "' needs a 'rate' (Hz) or a 'trigger' (one of its inputs)");
    }
    if (n.latency >= cfg.clock.duration && !cfg.already_reported("clock.duration"))
      error(n.latency_loc, base + ".latency", "latency must be shorter than the run's duration");
  }

  /// The producer of an input: its node index, or -1 (reported unless it
  /// is the consequence of an earlier error).
  int producer(const NodeConfig& n, const InputConfig& in, const std::string& path) {
    const int idx = g.find_node(in.from_node);
    if (idx >= 0) return g.nodes[idx].type ? idx : -1;  // a broken producer is reported already
    const std::string what =
        "input '" + n.name + "." + in.port + "' takes '" + in.from_node + "." + in.from_port + "'";
    if (const NodeRemoval* rm = cfg.removal_of(in.from_node)) {
      error(in.loc, path,
            what + ", but " + rm->layer + " removed node '" + in.from_node + "' (" + rm->loc.str() +
                "); connect the input to another node or disconnect it (" + in.port + ": null)");
      return -1;
    }
    error(in.loc, path,
          what + ": no node named '" + in.from_node + "'" +
              did_you_mean(in.from_node, cfg.node_names()) + "; nodes: " + join(cfg.node_names()));
    return -1;
  }

  void inputs(std::map<std::pair<int, int>, const InputConfig*>& fed) {
    for (std::size_t i = 0; i < g.nodes.size(); ++i) {
      const NodeConfig& n = *g.nodes[i].config;
      for (const auto& in : n.inputs) {
        const std::string path = "nodes." + n.name + ".inputs." + in.port;
        const ResolvedNode& to = g.nodes[i];
        if (cfg.already_reported(path)) continue;
        const int from = producer(n, in, path);
        if (from < 0 || !to.type) continue;
        input(static_cast<int>(i), from, in, path, fed);
      }
    }
  }

  void input(int to_idx, int from_idx, const InputConfig& in, const std::string& path,
             std::map<std::pair<int, int>, const InputConfig*>& fed) {
    const ResolvedNode& to = g.nodes[to_idx];
    const ResolvedNode& from = g.nodes[from_idx];
    const NodeSpec& ts = to.type->spec;
    const NodeSpec& fs = from.type->spec;
    ResolvedEdge re{from_idx, port_index(fs.outputs(), in.from_port), to_idx,
                    port_index(ts.inputs(), in.port), &in};
    if (re.to_port < 0) {
      if (const TypeChange* c =
              inherited_through(cfg, to.config->name, "inputs", in.port, in.loc)) {
        g.notes.push_back(drop_note(*c, path, "input '" + in.port + "'", in.loc));
        return;
      }
      error(in.key_loc, path,
            "node '" + to.config->name + "' (" + to.config->type + ") has no input '" + in.port +
                "'" + did_you_mean(in.port, bare_names(ts.inputs())) +
                "; inputs: " + (ts.inputs().empty() ? "(none)" : join(port_names(ts.inputs()))));
      return;
    }
    if (re.from_port < 0) {
      error(in.loc, path,
            "input '" + to.config->name + "." + in.port + "' takes '" + in.from_node + "." +
                in.from_port + "', but node '" + in.from_node + "' (" + from.config->type +
                ") has no output '" + in.from_port + "'" +
                did_you_mean(in.from_port, bare_names(fs.outputs())) +
                "; outputs: " + (fs.outputs().empty() ? "(none)" : join(port_names(fs.outputs()))));
      return;
    }
    const MessageType* ft = fs.outputs()[re.from_port].type;
    const MessageType* tt = ts.inputs()[re.to_port].type;
    if (ft->name != tt->name) {
      error(in.loc, path,
            "type mismatch: output '" + in.from_node + "." + in.from_port + "' sends " +
                std::string(ft->name) + " but input '" + to.config->name + "." + in.port +
                "' expects " + std::string(tt->name));
      return;
    }
    if (ft->fingerprint != tt->fingerprint) {
      char fa[32], fb[32];
      std::snprintf(fa, sizeof fa, "0x%016llx", static_cast<unsigned long long>(ft->fingerprint));
      std::snprintf(fb, sizeof fb, "0x%016llx", static_cast<unsigned long long>(tt->fingerprint));
      error(in.loc, path,
            "both ends use " + std::string(ft->name) +
                " but with different layouts (fingerprints " + fa + " and " + fb +
                "): the plugins were built against different SDK versions");
      return;
    }
    fed[{re.to_node, re.to_port}] = &in;
    g.edges.push_back(re);
  }

  void required_inputs(const std::map<std::pair<int, int>, const InputConfig*>& fed) {
    for (std::size_t i = 0; i < g.nodes.size(); ++i) {
      const auto& r = g.nodes[i];
      if (!r.type) continue;
      const auto& ins = r.type->spec.inputs();
      for (std::size_t p = 0; p < ins.size(); ++p) {
        const std::string path = "nodes." + r.config->name + ".inputs." + ins[p].name;
        if (!ins[p].options.required || fed.count({static_cast<int>(i), static_cast<int>(p)}))
          continue;
        // Written but in error (reported above): not "unconnected" as well.
        const bool written =
            std::any_of(r.config->inputs.begin(), r.config->inputs.end(),
                        [&](const InputConfig& c) { return c.port == ins[p].name; });
        if (written || cfg.already_reported(path)) continue;
        error(r.config->loc, path,
              "required input '" + r.config->name + "." + ins[p].name + "' (" +
                  std::string(ins[p].type->name) + ") is not connected; add '" + ins[p].name +
                  ": producer.output' under nodes." + r.config->name + ".inputs");
      }
    }
  }

  /// The output `rc` names, or false (with its error under `key`).
  bool output_ref(const RecordConfig& rc, const std::string& key, ResolvedRecord& out) {
    const int ni = g.find_node(rc.node);
    if (ni < 0) {
      const NodeRemoval* rm = cfg.removal_of(rc.node);
      error(rc.loc, key,
            "no node named '" + rc.node + "'" +
                (rm ? " (" + rm->layer + " removed it, " + rm->loc.str() + ")"
                    : did_you_mean(rc.node, cfg.node_names())));
      return false;
    }
    if (!g.nodes[ni].type) return false;
    const auto& outs = g.nodes[ni].type->spec.outputs();
    const int pi = port_index(outs, rc.port);
    if (pi < 0) {
      error(rc.loc, key,
            "node '" + rc.node + "' has no output '" + rc.port + "'" +
                did_you_mean(rc.port, bare_names(outs)) +
                "; outputs: " + (outs.empty() ? "(none)" : join(bare_names(outs))));
      return false;
    }
    out = {ni, pi, rc.node + "." + rc.port};
    return true;
  }

  void record() {
    for (const auto& rc : cfg.record) {
      ResolvedRecord r;
      if (output_ref(rc, "record", r)) g.record.push_back(std::move(r));
    }
  }

  /// An output of `video:` must carry `type`.
  bool typed_output(const RecordConfig& rc, const std::string& key, const MessageType& type,
                    const char* what, ResolvedRecord& out) {
    if (!output_ref(rc, key, out)) return false;
    const MessageType& t = *g.nodes[out.node].type->spec.outputs()[out.port].type;
    if (t.name == type.name) return true;
    std::vector<std::string> ok;
    for (const auto& n : g.nodes)
      if (n.type)
        for (const auto& o : n.type->spec.outputs())
          if (o.type->name == type.name) ok.push_back(n.config->name + "." + o.name);
    error(rc.loc, key,
          "'" + out.topic + "' carries " + std::string(t.name) + ", not " + what + " (" +
              std::string(type.name) + "); outputs that do: " + (ok.empty() ? "(none)" : join(ok)));
    return false;
  }

  void video() {
    const VideoConfig& v = cfg.video;
    if (!v.present) return;
    g.video.present = true;
    g.video.fps = v.fps;
    g.video.height = v.height;
    for (std::size_t i = 0; i < v.views.size(); ++i) {
      ResolvedRecord r;
      if (typed_output(v.views[i], "video.views[" + std::to_string(i) + "]",
                       message_type<msgs::Image>(), "an image", r))
        g.video.views.push_back(std::move(r));
    }
    if (v.has_status)
      g.video.has_status = typed_output(v.status, "video.status", message_type<msgs::TaskStatus>(),
                                        "a task status", g.video.status);
  }

  ResolvedGraph run() {
    g.pipeline = &cfg;
    for (const auto& n : cfg.nodes) {
      ResolvedNode r;
      r.config = &n;
      node_type(r);
      if (r.type) {
        params(r);
        activation(r);
      }
      g.nodes.push_back(std::move(r));
    }
    std::map<std::pair<int, int>, const InputConfig*> fed;
    inputs(fed);
    required_inputs(fed);
    record();
    video();
    detail::resolve_faults(cfg, g, diags);
    return std::move(g);
  }
};

/// Whether plugin `name` (not listed) may have one of the `missing` types:
/// not if it is loaded already, or if the plugin index says it has none of
/// them or was refused. A plugin the index does not describe freshly is
/// loaded to find out (PluginIndex::read did that already).
bool worth_loading(const PluginRegistry& registry, const std::string& name,
                   const std::map<std::string, const NodeConfig*>& missing) {
  if (std::any_of(registry.plugins().begin(), registry.plugins().end(),
                  [&](const auto& p) { return p->name == name; }))
    return false;
  const PluginIndexEntry* e = registry.index().find_file("amflow_" + name + ".so");
  if (!e) return true;
  return e->error.empty() && std::any_of(e->node_types.begin(), e->node_types.end(),
                                         [&](const std::string& t) { return missing.count(t); });
}

}  // namespace

bool load_plugins(const PipelineConfig& cfg, PluginRegistry& registry,
                  std::vector<Diagnostic>& diags, std::vector<Diagnostic>* notes) {
  bool ok = true;
  for (const auto& [name, loc] : cfg.plugins) {
    try {
      registry.load(name, cfg.file.parent_path());
    } catch (const PluginError& e) {
      diags.push_back({loc, "plugins", e.what()});
      ok = false;
    }
  }
  if (!ok) return false;
  // A node type that no listed plugin provides is looked for in the other
  // plugins on the search path (a variant or --set that swaps a node for
  // one of another plugin need not also edit `plugins:`), and said so.
  std::map<std::string, const NodeConfig*> missing;
  for (const auto& n : cfg.nodes)
    if (n.valid && !n.type.empty() && !registry.find_type(n.type)) missing.emplace(n.type, &n);
  if (missing.empty()) return true;
  for (const auto& name : registry.available()) {
    if (missing.empty()) break;
    if (!worth_loading(registry, name, missing)) continue;
    try {
      const auto plugin = registry.load(name);
      for (const auto& t : plugin->node_types) {
        const auto it = missing.find(t);
        if (it == missing.end()) continue;
        if (notes)
          notes->push_back({it->second->type_loc, "nodes." + it->second->name + ".type",
                            "node type '" + t + "' comes from plugin '" + plugin->name +
                                "', which 'plugins:' does not list; loaded it from " +
                                plugin->path.string()});
        missing.erase(it);
      }
    } catch (const PluginError&) {
      // Not usable here; had it been listed, its own error would be reported.
    }
  }
  return true;
}

ResolvedGraph resolve_graph(const PipelineConfig& cfg, const PluginRegistry& registry,
                            std::vector<Diagnostic>& diags, bool plugins_failed) {
  const std::size_t before = diags.size();
  ResolvedGraph g = Resolver{cfg, registry, diags, plugins_failed, {}}.run();
  // The order needs a complete graph; an algebraic loop is an error too.
  if (diags.size() == before) detail::collect(diags, [&] { detail::order_nodes(g); });
  return g;
}

ResolvedGraph resolve_graph(const PipelineConfig& cfg, PluginRegistry& registry) {
  std::vector<Diagnostic> diags;
  const bool ok = load_plugins(cfg, registry, diags);
  ResolvedGraph g = resolve_graph(cfg, registry, diags, !ok);
  if (!diags.empty()) throw ConfigurationError(sorted_diagnostics(std::move(diags)));
  return g;
}

namespace {

// One pass over the phases, all errors collected: read, load the plugins,
// resolve.
void prepare_into(const std::filesystem::path& file, const LoadOptions& opts,
                  PluginRegistry& registry, PipelineConfig& cfg, ResolvedGraph& graph,
                  std::vector<Diagnostic>& diags) {
  cfg = read_pipeline(file, opts, diags);
  if (cfg.tree.is_null()) return;  // the file itself could not be read
  std::vector<Diagnostic> notes;
  const bool ok = load_plugins(cfg, registry, diags, &notes);
  graph = resolve_graph(cfg, registry, diags, !ok);
  graph.notes.insert(graph.notes.begin(), notes.begin(), notes.end());
  graph.notes = sorted_diagnostics(std::move(graph.notes));
}

std::string diag_key(const Diagnostic& d) { return d.loc.str() + "|" + d.message; }

}  // namespace

std::unique_ptr<PreparedPipeline> prepare_pipeline(const std::filesystem::path& file,
                                                   const LoadOptions& opts,
                                                   const PrepareOptions& popts) {
  auto p = std::make_unique<PreparedPipeline>();
  std::vector<std::filesystem::path> dirs = popts.plugin_dirs;
  if (dirs.empty()) {
    std::error_code ec;
    const auto canon = std::filesystem::weakly_canonical(file, ec);
    dirs = PluginRegistry::default_search_path((canon.empty() ? file : canon).parent_path());
  }
  p->registry = std::make_unique<PluginRegistry>(std::move(dirs));
  std::vector<Diagnostic> diags;
  prepare_into(file, opts, *p->registry, p->cfg, p->graph, diags);
  if (popts.check_variants && opts.variant.empty()) {
    std::set<std::string> base;
    for (const auto& d : diags) base.insert(diag_key(d));
    for (const auto& v : p->cfg.variants) {
      PipelineConfig vc;
      ResolvedGraph vg;
      std::vector<Diagnostic> vd;
      LoadOptions vo = opts;
      vo.variant = v.name;
      prepare_into(file, vo, *p->registry, vc, vg, vd);
      for (auto& d : vd)
        if (!base.count(diag_key(d))) {
          d.message = "with variant '" + v.name + "': " + d.message;
          diags.push_back(std::move(d));
        }
    }
  }
  if (!diags.empty()) throw ConfigurationError(sorted_diagnostics(std::move(diags)));
  return p;
}

}  // namespace amflow
