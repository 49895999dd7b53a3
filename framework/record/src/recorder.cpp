#include "amflow/framework/recorder.hpp"

#include <cmath>
#include <map>

namespace amflow {

namespace {

struct NameSink final : FieldSink {
  std::vector<FieldColumn> columns;
  std::map<std::string, int> seen;
  std::string current;
  void value(const SinkField& f, std::size_t index, std::size_t, double) override {
    std::string base =
        f.shape == FieldShape::kCount ? "num_" + std::string(f.name) : std::string(f.name);
    if (index == 0) {
      // Repeated field names (e.g. the waypoints of a plan) get #1, #2, ...
      const int k = seen[base]++;
      current = k == 0 ? base : base + "#" + std::to_string(k);
    }
    static const char* kXyz[] = {"x", "y", "z"};
    static const char* kWxyz[] = {"w", "x", "y", "z"};
    std::string name;
    switch (f.shape) {
      case FieldShape::kScalar:
      case FieldShape::kCount:
        name = current;
        break;
      case FieldShape::kVector3:
        name = current + "." + kXyz[index];
        break;
      case FieldShape::kQuaternion:
        name = current + "." + kWxyz[index];
        break;
      case FieldShape::kArray:
        name = current + "[" + std::to_string(index) + "]";
        break;
    }
    columns.push_back({std::move(name), std::string(f.unit), std::string(f.frame)});
  }
};

struct ValueSink final : FieldSink {
  std::vector<double>* out;
  std::size_t start, count, n = 0;
  void value(const SinkField&, std::size_t, std::size_t, double v) override {
    if (n < count) (*out)[start + n] = v;
    ++n;
  }
};

}  // namespace

std::vector<FieldColumn> field_column_info(const MessageType& type, const void* msg) {
  NameSink s;
  type.visit(msg, s);
  return std::move(s.columns);
}

std::vector<std::string> field_columns(const MessageType& type, const void* msg) {
  std::vector<std::string> names;
  for (auto& c : field_column_info(type, msg)) names.push_back(std::move(c.name));
  return names;
}

class Recorder::Tap final : public InputPortImpl {
 public:
  Tap(Series& s, const MessageType& type)
      : InputPortImpl("record:" + s.topic, type, InputOptions{false, false, 0}), s_(s) {}
  void deliver(std::shared_ptr<const void>&& msg) override {
    if (s_.t.empty() && s_.columns.empty()) {
      for (auto& c : field_column_info(type(), msg.get())) {
        s_.columns.push_back(std::move(c.name));
        s_.units.push_back(c.unit == kUnitOfPort ? s_.port_unit : std::move(c.unit));
        s_.frames.push_back(std::move(c.frame));
      }
    }
    const std::size_t start = s_.values.size();
    s_.values.resize(start + s_.columns.size(), std::nan(""));
    ValueSink v;
    v.out = &s_.values;
    v.start = start;
    v.count = s_.columns.size();
    type().visit(msg.get(), v);
    s_.t.push_back(type().stamp(msg.get()).seconds());
  }

 private:
  Series& s_;
};

void Recorder::tap_recorded(const ResolvedGraph& g,
                            std::vector<std::pair<ResolvedRecord, InputPortImpl*>>& taps) {
  for (const ResolvedRecord& rec : g.record) {
    const PortSpec& spec = g.nodes[rec.node].type->spec.outputs()[rec.port];
    taps.emplace_back(rec, &add(rec.topic, *spec.type, spec.unit));
  }
}

void Recorder::drain(std::vector<SeriesRows>& out) {
  for (std::size_t i = 0; i < series_.size(); ++i) {
    Series& s = *series_[i];
    if (s.rows() == s.drained) continue;
    SeriesRows r;
    r.series = i;
    const std::size_t nc = s.columns.size();
    r.t.assign(s.t.begin() + static_cast<std::ptrdiff_t>(s.drained), s.t.end());
    r.values.assign(s.values.begin() + static_cast<std::ptrdiff_t>(s.drained * nc), s.values.end());
    if (keep_) {
      s.drained = s.rows();
    } else {
      s.t.clear();  // capacity kept: no allocation in the next second's deliveries
      s.values.clear();
      s.drained = 0;
    }
    out.push_back(std::move(r));
  }
}

InputPortImpl& Recorder::add(const std::string& topic, const MessageType& type,
                             const std::string& port_unit) {
  auto s = std::make_unique<Series>();
  s->topic = topic;
  s->type = std::string(type.name);
  s->port_unit = port_unit;
  series_.push_back(std::move(s));
  taps_.push_back(std::make_unique<Tap>(*series_.back(), type));
  return *taps_.back();
}

}  // namespace amflow
