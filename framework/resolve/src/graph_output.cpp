// The resolved pipeline as YAML (the run folder's pipeline.yaml) and as
// Graphviz DOT (`amflow graph`).
#include <sstream>

#include "graph_internal.hpp"

namespace amflow {

namespace {

YNode scalar(const std::string& s) { return YNode::scalar(s, Loc{}); }

/// One node as the resolved pipeline has it: every parameter, defaults
/// included, and its inputs.
YNode node_document(const ResolvedGraph& g, const ResolvedNode& r) {
  const Loc none;
  YNode n = YNode::map(none);
  n.set("type", none, scalar(r.config->type));
  if (r.trigger_input >= 0)
    n.set("trigger", none, scalar(r.config->trigger));
  else
    n.set("rate", none, scalar(fmt_double(r.rate)));
  if (r.config->latency > 0) n.set("latency", none, scalar(fmt_double(r.config->latency)));
  n.set("on_fault", none, scalar(to_string(r.config->on_fault)));
  YNode inputs = YNode::map(none);
  for (const auto& e : g.edges)
    if (g.nodes[e.to_node].config == r.config)
      inputs.set(e.input->port, none, scalar(e.input->from_node + "." + e.input->from_port));
  if (!inputs.entries().empty()) n.set("inputs", none, inputs);
  YNode params = YNode::map(none);
  for (const auto& spec : r.type->spec.params()) {
    const std::string& k = spec.name;
    const ParamValue& v = r.params.at(k);
    if (const auto* l = std::get_if<std::vector<double>>(&v)) {
      YNode s = YNode::seq(none);
      for (double d : *l) s.items().push_back(scalar(fmt_double(d)));
      params.set(k, none, s);
    } else if (const auto* str = std::get_if<std::string>(&v)) {
      params.set(k, none, YNode::scalar(*str, none, true));
    } else {
      params.set(k, none, scalar(param_to_string(v)));
    }
  }
  n.set("params", none, params);
  return n;
}

YNode video_document(const ResolvedVideo& video) {
  const Loc none;
  YNode v = YNode::map(none);
  YNode views = YNode::seq(none);
  for (const auto& r : video.views) views.items().push_back(scalar(r.topic));
  v.set("views", none, views);
  if (video.has_status) v.set("status", none, scalar(video.status.topic));
  v.set("fps", none, scalar(fmt_double(video.fps)));
  v.set("height", none, scalar(std::to_string(video.height)));
  return v;
}

/// One fault, enabled or not, with every key its kind reads.
YNode fault_document(const FaultConfig& f) {
  const Loc none;
  YNode m = YNode::map(none);
  const std::string ref = f.port.empty() ? f.node : f.node + "." + f.port;
  m.set(f.target == FaultConfig::Target::kInput    ? "input"
        : f.target == FaultConfig::Target::kOutput ? "output"
                                                   : "node",
        none, scalar(ref));
  m.set("kind", none, scalar(to_string(f.kind)));
  if (f.has_window) {
    YNode w = YNode::seq(none);
    w.items().push_back(scalar(fmt_double(f.start)));
    w.items().push_back(scalar(fmt_double(f.end)));
    m.set("window", none, w);
  }
  if (f.rate > 0) m.set("rate", none, scalar(fmt_double(f.rate)));
  m.set("enabled", none, scalar(f.enabled ? "true" : "false"));
  switch (f.kind) {
    case FaultKind::kDelay:
      m.set("delay", none, scalar(fmt_double(f.delay)));
      break;
    case FaultKind::kFreeze:
      m.set("restamp", none, scalar(f.restamp ? "true" : "false"));
      break;
    case FaultKind::kNoise:
      m.set("sigma", none, scalar(fmt_double(f.sigma)));
      break;
    case FaultKind::kSpike:
      m.set("magnitude", none, scalar(fmt_double(f.magnitude)));
      break;
    case FaultKind::kNonfinite:
      m.set("value", none, scalar(f.inf ? "inf" : "nan"));
      break;
    case FaultKind::kDegrade:
      m.set("keep", none, scalar(fmt_double(f.keep)));
      break;
    case FaultKind::kOverrun:
      m.set("duration", none, scalar(fmt_double(f.duration)));
      break;
    default:
      break;
  }
  return m;
}

}  // namespace

YNode resolved_document(const ResolvedGraph& g) {
  const PipelineConfig& c = *g.pipeline;
  const Loc none;
  YNode doc = YNode::map(none);
  doc.set("amflow", none, scalar(std::to_string(kPipelineSchemaVersion)));
  doc.set("name", none, scalar(c.name));
  if (!c.description.empty()) doc.set("description", none, scalar(c.description));
  if (!c.variant.empty()) doc.set("variant", none, scalar(c.variant));
  YNode plugins = YNode::seq(none);
  for (const auto& p : c.plugins) plugins.items().push_back(scalar(p.first));
  doc.set("plugins", none, plugins);
  YNode clock = YNode::map(none);
  clock.set("mode", none, scalar(to_string(c.clock.mode)));
  clock.set("duration", none, scalar(fmt_double(c.clock.duration)));
  clock.set("seed", none, scalar(std::to_string(c.clock.seed)));
  doc.set("clock", none, clock);
  YNode nodes = YNode::map(none);
  for (const auto& r : g.nodes) nodes.set(r.config->name, none, node_document(g, r));
  doc.set("nodes", none, nodes);
  if (!g.record.empty()) {
    YNode rec = YNode::seq(none);
    for (const auto& r : g.record) rec.items().push_back(scalar(r.topic));
    doc.set("record", none, rec);
  }
  if (g.video.present) doc.set("video", none, video_document(g.video));
  // Every fault, enabled or not, with every key its kind reads: the run
  // folder's pipeline.yaml reproduces the faults.
  if (!c.faults.empty()) {
    YNode faults = YNode::map(none);
    for (const auto& f : c.faults) faults.set(f.name, none, fault_document(f));
    doc.set("faults", none, faults);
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
    os << "  \"" << e.input->from_node << "\":o_" << e.input->from_port << " -> \""
       << g.nodes[e.to_node].config->name << "\":i_" << e.input->port << " [label=\""
       << out.type->name << "\"" << (in.options.feedthrough ? "" : ", style=dashed") << "];\n";
  }
  os << "}\n";
  return os.str();
}

}  // namespace amflow
