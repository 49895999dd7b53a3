// The Context a node sees (parameters, ports, time, randomness, metrics,
// paths, end_run) and its logger.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "engine_internal.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {

const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      return "error";
  }
  return "?";
}

std::string format_time(Time t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%10.4f", t.seconds());
  return buf;
}

/// Where a relative path given in a parameter may live, in order: the folder
/// of the file that set the parameter (the working directory for --set),
/// each AMFLOW_DATA_PATH entry, the install prefix's share/amflow (the
/// prefix derived from the plugin's location, <prefix>/lib/amflow/plugins).
/// Never the source tree amflow was compiled in.
std::vector<fs::path> path_candidates(const ResolvedNode& res, std::string_view param_name,
                                      const fs::path& p) {
  std::vector<fs::path> candidates;
  const auto lit = res.param_locs.find(param_name);
  if (lit != res.param_locs.end() && lit->second.file && lit->second.file->rfind("--set", 0) != 0)
    candidates.push_back(fs::path(*lit->second.file).parent_path() / p);
  else
    candidates.push_back(fs::current_path() / p);
  if (const char* env = std::getenv("AMFLOW_DATA_PATH")) {
    std::stringstream ss(env);
    std::string part;
    while (std::getline(ss, part, ':'))
      if (!part.empty()) candidates.push_back(fs::path(part) / p);
  }
  const fs::path prefix =
      res.type->plugin->path.parent_path().parent_path().parent_path().parent_path();
  candidates.push_back(prefix / "share" / "amflow" / p);
  return candidates;
}

}  // namespace

// ------------------------------------------------------------ logger

void NodeLogger::write(LogLevel level, std::string_view text) {
  std::string line = "[" + format_time(now_) + "] [" + name_ + "] " + level_name(level) + ": ";
  line += text;
  std::lock_guard lock(mutex_);
  if (sink_.write) sink_.write(line);
  if (level >= sink_.terminal_level) std::fprintf(stderr, "%s\n", line.c_str());
}

// ------------------------------------------------------------ context

const std::string& NodeContext::node_name() const { return rt_.name(); }

void NodeContext::end_run(std::string_view reason) {
  std::lock_guard lock(eng_.end_mutex);
  if (eng_.end_requested.load()) return;
  eng_.end_reason = rt_.name() + ": " + std::string(reason);
  eng_.end_requested.store(true);
}

double NodeContext::rate() const { return rt_.setup().rate; }

const ParamValue& NodeContext::param_value(std::string_view name) const {
  if (const ParamValue* v = rt_.param(name)) return *v;
  throw ConfigError(std::string(name), "node type '" + rt_.resolved().config->type +
                                           "' reads parameter '" + std::string(name) +
                                           "' that its describe() does not declare");
}

InputPort& NodeContext::input_port(std::string_view name, const MessageType& type) {
  for (std::size_t i = 0; i < rt_.num_inputs(); ++i) {
    InputPortImpl& in = rt_.input(i);
    if (in.name() == name) {
      if (in.type().name != type.name)
        throw ConfigError("", "input '" + std::string(name) + "' is declared as " +
                                  std::string(in.type().name) + " but bound as " +
                                  std::string(type.name));
      return in;
    }
  }
  throw ConfigError("", "input '" + std::string(name) + "' is not declared by node type '" +
                            rt_.resolved().config->type + "'");
}

OutputPort& NodeContext::output_port(std::string_view name, const MessageType& type) {
  for (std::size_t i = 0; i < rt_.num_outputs(); ++i) {
    OutputPortImpl& out = rt_.output(i);
    if (out.name() == name) {
      if (out.type().name != type.name)
        throw ConfigError("", "output '" + std::string(name) + "' is declared as " +
                                  std::string(out.type().name) + " but bound as " +
                                  std::string(type.name));
      return out;
    }
  }
  throw ConfigError("", "output '" + std::string(name) + "' is not declared by node type '" +
                            rt_.resolved().config->type + "'");
}

Time NodeContext::now() const { return rt_.now(); }
Logger& NodeContext::log() { return rt_.log(); }
Rng& NodeContext::rng() { return rt_.rng(); }
std::uint64_t NodeContext::seed() const { return eng_.graph.pipeline->clock.seed; }

void NodeContext::set_metric(std::string_view key, double value) { rt_.set_metric(key, value); }

// `${run_dir}` is the one variable load leaves for the engine (it alone
// knows the folder): every string parameter that names it gets the run
// folder's absolute path, before the node's configure() reads it.
void Engine::Impl::substitute_run_dir(NodeRuntime& rt, std::vector<Diagnostic>& diags) const {
  static constexpr std::string_view kVar = "${run_dir}";
  const ResolvedNode& r = rt.resolved();
  for (const auto& [key, value] : r.params) {
    const auto* s = std::get_if<std::string>(&value);
    if (!s || s->find(kVar) == std::string::npos) continue;
    if (opts.run_dir.empty()) {
      const auto loc = r.param_locs.find(key);
      diags.push_back({loc != r.param_locs.end() ? loc->second : r.config->loc,
                       "nodes." + rt.name() + ".params." + key,
                       "'" + *s +
                           "' names ${run_dir}, the run's folder, but this run has "
                           "none (it writes no run folder); give the parameter a path of its own"});
      continue;
    }
    std::error_code ec;
    const fs::path abs = fs::absolute(opts.run_dir, ec);
    const std::string dir = (ec ? opts.run_dir : abs).string();
    std::string out = *s;
    for (auto p = out.find(kVar); p != std::string::npos; p = out.find(kVar, p + dir.size()))
      out.replace(p, kVar.size(), dir);
    rt.substitute(key, std::move(out));
  }
}

std::string resolve_param_path(const ResolvedNode& node, std::string_view param_name,
                               const std::string& value) {
  const fs::path p = value;
  if (p.empty() || p.is_absolute()) return p.string();
  const std::vector<fs::path> candidates = path_candidates(node, param_name, p);
  for (const auto& c : candidates)
    if (fs::exists(c)) return c.lexically_normal().string();
  return candidates.front().lexically_normal().string();
}

std::string NodeContext::resolve_path(std::string_view param_name) const {
  const auto& v = param_value(param_name);
  const auto* s = std::get_if<std::string>(&v);
  if (!s)
    throw ConfigError(std::string(param_name),
                      "parameter '" + std::string(param_name) + "' is not a path");
  return resolve_param_path(rt_.resolved(), param_name, *s);
}

}  // namespace amflow
