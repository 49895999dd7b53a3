// The run summary `amflow run` prints (and the Python binding returns).
#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "amflow/framework/run_session.hpp"

namespace amflow {

namespace {

// printf into a string.
void add(std::string& s, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void add(std::string& s, const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  s += buf;
}

void node_table(std::string& s, const RunResult& r, bool realtime) {
  add(s, "  %-16s %-20s %9s %7s %9s %10s%s\n", "node", "type", "steps", "faults", "overruns",
      "max step", realtime ? "  deadline misses" : "");
  for (const auto& n : r.nodes) {
    add(s, "  %-16s %-20s %9llu %7llu %9llu %10s", n.name.c_str(), n.type.c_str(),
        static_cast<unsigned long long>(n.steps), static_cast<unsigned long long>(n.faults),
        static_cast<unsigned long long>(n.overruns), human_seconds(n.max_step_seconds).c_str());
    if (realtime) add(s, "  %15llu", static_cast<unsigned long long>(n.deadline_misses));
    add(s, "%s\n", n.disabled ? "  (disabled after fault)" : "");
  }
}

// Realtime: each input's message age at its consumer's step (ages.csv).
void age_table(std::string& s, const RunResult& r) {
  if (r.ages.empty()) return;
  int width = static_cast<int>(std::strlen("message age (ms)"));
  std::vector<std::string> names;
  for (const auto& a : r.ages) {
    names.push_back(a.node + "." + a.input + " <- " + a.producer);
    width = std::max(width, static_cast<int>(names.back().size()));
  }
  add(s, "  %-*s %9s %9s %9s %9s %9s %9s\n", width, "message age (ms)", "count", "mean", "p50",
      "p90", "p99", "max");
  for (std::size_t i = 0; i < r.ages.size(); ++i) {
    const auto& a = r.ages[i];
    add(s, "  %-*s %9llu", width, names[i].c_str(), static_cast<unsigned long long>(a.count));
    if (a.count)
      add(s, " %9.3f %9.3f %9.3f %9.3f %9.3f", a.mean_ms, a.p50_ms, a.p90_ms, a.p99_ms, a.max_ms);
    if (a.negative)
      add(s, "  (%llu stamped after the step)", static_cast<unsigned long long>(a.negative));
    add(s, "\n");
  }
}

}  // namespace

std::string human_seconds(double s) {
  char b[32];
  if (s < 1e-3)
    std::snprintf(b, sizeof b, "%.1f us", s * 1e6);
  else if (s < 1)
    std::snprintf(b, sizeof b, "%.2f ms", s * 1e3);
  else
    std::snprintf(b, sizeof b, "%.2f s", s);
  return b;
}

std::string summary_text(const RunSession& session, const RunOutcome& outcome) {
  const PipelineConfig& cfg = session.config();
  const RunResult& r = outcome.result;
  const bool realtime = cfg.clock.mode == ClockMode::kRealtime;
  std::string s;
  add(s, "run '%s'%s seed %llu %s: %.2f s %s in %.2f s wall (%.1fx real time)\n", cfg.name.c_str(),
      cfg.variant.empty() ? "" : (" variant '" + cfg.variant + "'").c_str(),
      static_cast<unsigned long long>(cfg.clock.seed), to_string(r.status), r.sim_time.seconds(),
      realtime ? "paced to the wall clock" : "of sim time", r.wall_seconds,
      r.wall_seconds > 0 ? r.sim_time.seconds() / r.wall_seconds : 0.0);
  if (!r.message.empty()) add(s, "  %s\n", r.message.c_str());
  node_table(s, r, realtime);
  age_table(s, r);
  add(s, "  metrics:\n");
  int width = 0;
  for (const auto& [k, v] : r.metrics) width = std::max(width, static_cast<int>(k.size()));
  for (const auto& [k, v] : r.metrics)
    if (k.rfind("engine.", 0) != 0) add(s, "    %-*s %.6g\n", width, k.c_str(), v);
  for (const auto& o : outcome.sinks)
    if (!o.report.line.empty()) add(s, "  %s\n", o.report.line.c_str());
  if (!outcome.folder.empty()) add(s, "  run folder: %s\n", outcome.folder.c_str());
  return s;
}

}  // namespace amflow
