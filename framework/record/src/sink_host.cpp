#include "amflow/framework/sink_host.hpp"

#include <algorithm>
#include <stdexcept>

#include "amflow/framework/diagnostics.hpp"

namespace amflow {

namespace {

/// The input a sink's tap is: each delivered message goes to the sink.
class SinkTap final : public InputPortImpl {
 public:
  SinkTap(Sink& sink, std::size_t id, const std::string& name, const MessageType& type)
      : InputPortImpl(name, type, InputOptions{false, false, 0}), sink_(sink), id_(id) {}
  void deliver(std::shared_ptr<const void>&& msg) override {
    sink_.on_message(id_, std::move(msg));
  }

 private:
  Sink& sink_;
  std::size_t id_;
};

}  // namespace

struct SinkHost::Entry final : SinkContext {
  SinkHost* host = nullptr;
  std::string name;
  std::shared_ptr<Sink> sink;
  std::map<std::string, ParamValue, std::less<>> options;
  std::vector<std::unique_ptr<SinkTap>> taps;
  std::vector<ResolvedRecord> tapped;
  bool opening = false, opened = false, finished = false;

  const std::filesystem::path& run_dir() const override { return host->dir_; }
  bool realtime() const override { return host->g_.pipeline->clock.mode == ClockMode::kRealtime; }
  const std::string& pipeline_name() const override { return host->g_.pipeline->name; }
  const std::string& variant() const override { return host->g_.pipeline->variant; }
  std::uint64_t seed() const override { return host->g_.pipeline->clock.seed; }
  const std::vector<SinkOutput>& outputs() const override { return host->outputs_; }
  const ParamValue* node_param(std::string_view node, std::string_view param) const override {
    for (const auto& n : host->g_.nodes)
      if (n.config->name == node) {
        const auto it = n.params.find(param);
        return it == n.params.end() ? nullptr : &it->second;
      }
    return nullptr;
  }
  const ParamValue& option(std::string_view key) const override {
    const auto it = options.find(key);
    if (it == options.end())
      throw SinkOptionError(std::string(key),
                            "sink '" + name + "' declares no option '" + std::string(key) + "'");
    return it->second;
  }
  void log(const std::string& line) override { host->log_(line); }
  std::size_t tap(std::size_t index) override {
    if (!opening) throw std::logic_error("sink '" + name + "': tap() outside open()");
    if (index >= host->outputs_.size())
      throw std::out_of_range("sink '" + name + "': output " + std::to_string(index) + " of " +
                              std::to_string(host->outputs_.size()));
    const SinkOutput& o = host->outputs_[index];
    const std::size_t id = taps.size();
    taps.push_back(std::make_unique<SinkTap>(*sink, id, name + ":" + o.topic(), *o.type));
    // outputs_ lists the nodes' outputs in order: find the indices back.
    for (std::size_t n = 0; n < host->g_.nodes.size(); ++n)
      if (host->g_.nodes[n].config->name == o.node) {
        const auto& outs = host->g_.nodes[n].type->spec.outputs();
        for (std::size_t p = 0; p < outs.size(); ++p)
          if (outs[p].name == o.port)
            tapped.push_back({static_cast<int>(n), static_cast<int>(p), o.topic()});
      }
    return id;
  }
};

SinkHost::SinkHost(const ResolvedGraph& g, std::filesystem::path run_dir,
                   std::function<void(const std::string&)> log)
    : g_(g), dir_(std::move(run_dir)), log_(std::move(log)), outputs_(outputs_of(g)) {}

SinkHost::~SinkHost() = default;

// The recorded outputs first (in the order of record:), then those that feed
// a node (in the order of the inputs that name them), then the others (node
// order): a sink that takes "the recorded outputs and the sensors" gets them
// in the pipeline's own order.
std::vector<SinkOutput> SinkHost::outputs_of(const ResolvedGraph& g) {
  std::vector<std::pair<int, int>> order;
  auto take = [&](int n, int p) {
    if (std::find(order.begin(), order.end(), std::pair{n, p}) == order.end())
      order.emplace_back(n, p);
  };
  for (const ResolvedRecord& r : g.record) take(r.node, r.port);
  for (const ResolvedEdge& e : g.edges) take(e.from_node, e.from_port);
  for (std::size_t n = 0; n < g.nodes.size(); ++n)
    for (std::size_t p = 0; p < g.nodes[n].type->spec.outputs().size(); ++p)
      take(static_cast<int>(n), static_cast<int>(p));
  std::vector<SinkOutput> out;
  for (const auto& np : order) {
    const int ni = np.first, pi = np.second;  // named, not bound: lambdas capture them
    const ResolvedNode& node = g.nodes[static_cast<std::size_t>(ni)];
    const PortSpec& port = node.type->spec.outputs()[static_cast<std::size_t>(pi)];
    SinkOutput o;
    o.node = node.config->name;
    o.port = port.name;
    o.port_index = static_cast<std::size_t>(pi);
    o.node_type = node.type->name;
    o.type = port.type;
    o.feeds_node = std::any_of(g.edges.begin(), g.edges.end(), [&](const ResolvedEdge& e) {
      return e.from_node == ni && e.from_port == pi;
    });
    o.recorded = std::any_of(g.record.begin(), g.record.end(),
                             [&](const ResolvedRecord& r) { return r.node == ni && r.port == pi; });
    out.push_back(std::move(o));
  }
  return out;
}

void SinkHost::add(std::string name, std::shared_ptr<Sink> sink, const SinkSpec& spec,
                   const std::map<std::string, std::string>& options) {
  auto e = std::make_unique<Entry>();
  e->host = this;
  e->name = std::move(name);
  e->sink = std::move(sink);
  std::vector<std::string> declared;
  for (const ParamSpec& o : spec.options()) {
    declared.push_back(o.name);
    if (o.default_value) e->options.emplace(o.name, *o.default_value);
  }
  for (const auto& kv : options) {
    const std::string& key = kv.first;  // named, not bound: the lambda captures it
    const std::string& value = kv.second;
    const auto it = std::find_if(spec.options().begin(), spec.options().end(),
                                 [&](const ParamSpec& o) { return o.name == key; });
    if (it == spec.options().end())
      throw SinkOptionError(
          key, "sink '" + e->name + "' has no option '" + key + "'" + did_you_mean(key, declared) +
                   "; options: " + (declared.empty() ? "(none)" : join(declared)));
    if (!it->choices.empty() &&
        std::find(it->choices.begin(), it->choices.end(), value) == it->choices.end())
      throw SinkOptionError(key, "sink '" + e->name + "': option '" + key + "' is '" + value + "'" +
                                     did_you_mean(value, it->choices) +
                                     "; valid: " + join(it->choices));
    e->options.insert_or_assign(key, ParamValue(value));
  }
  entries_.push_back(std::move(e));
}

void SinkHost::open(std::vector<std::pair<ResolvedRecord, InputPortImpl*>>& taps) {
  for (auto& e : entries_) {
    e->opening = true;
    try {
      e->sink->open(*e);
    } catch (...) {
      e->opening = false;
      finish(Time{});  // the ones opened before it close what they opened
      throw;
    }
    e->opening = false;
    e->opened = true;
    for (std::size_t i = 0; i < e->taps.size(); ++i)
      taps.emplace_back(e->tapped[i], e->taps[i].get());
  }
}

std::vector<SinkOutcome> SinkHost::finish(Time end) {
  std::vector<SinkOutcome> out;
  for (auto& e : entries_) {
    if (!e->opened || e->finished) continue;
    e->finished = true;
    SinkOutcome o;
    o.name = e->name;
    try {
      o.report = e->sink->finish(end);
    } catch (const std::exception& ex) {
      o.failed = true;
      o.error = ex.what();
    }
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace amflow
