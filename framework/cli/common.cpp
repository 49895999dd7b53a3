// The pieces the `amflow` command's files share (cli.hpp).
#include <sys/wait.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/sinks.hpp"
#include "cli.hpp"

namespace fs = std::filesystem;

namespace amflow::cli {

std::atomic<bool> g_interrupted{false};
volatile std::sig_atomic_t g_signal = 0;

namespace {

// SIGINT, SIGTERM and SIGHUP ask the run to stop cleanly: the engine ends
// the run at the next tick, every node's stop() runs, the results are
// written, and the exit status is 128 + the signal. A second one ends the
// process at once (run.db keeps what it had committed).
extern "C" void on_run_stop_signal(int sig) {
  if (g_signal != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
  g_interrupted = true;
}

}  // namespace

void catch_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_run_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

int stop_signal() { return g_signal != 0 ? g_signal : SIGINT; }

// Seeds are unsigned 64-bit integers (clock.seed, Rng): anything else is an
// error that says so, before CLI11 converts the text.
const CLI::Validator kSeedValidator(
    [](std::string& s) -> std::string {
      std::uint64_t v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (s.empty() || ec != std::errc() || end != s.data() + s.size())
        return "seeds are integers from 0 to 18446744073709551615 (2^64-1), not '" + s + "'";
      return {};
    },
    "0..2^64-1", "seed");

// Counts (--seeds, --jobs, --demos) are ints from 1: CLI::PositiveNumber
// would print its range as 0 to 1.8e308 with 300 digits.
const CLI::Validator kCountValidator(
    [](std::string& s) -> std::string {
      int v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < 1)
        return "must be an integer from 1 to " + std::to_string(INT_MAX) + ", not '" + s + "'";
      return {};
    },
    "1..2^31-1", "count");

void Common::add(CLI::App* app) {
  app->add_option("pipeline", pipeline, "Pipeline YAML file")->required();
  app->add_option(
      "--set", sets,
      "Override a key: KEY.PATH=VALUE (repeatable), e.g. nodes.controller.params.horizon=30");
  app->add_option("--variant", variant, "Apply a variant from the pipeline's 'variants:'");
  app->add_option_function<std::uint64_t>(
         "--seed", [this](const std::uint64_t& v) { seed = v; }, "Run seed (overrides clock.seed)")
      ->check(kSeedValidator);
}

LoadOptions Common::options() const {
  LoadOptions o;
  o.sets = sets;
  o.variant = variant;
  o.seed = seed;
  return o;
}

void print_diagnostic(const Diagnostic& d) {
  std::fprintf(stderr, "%s\n", d.str().c_str());
  if (!d.loc.file || d.loc.line <= 0) return;
  std::ifstream in(*d.loc.file);
  std::string line;
  for (int i = 0; i < d.loc.line && std::getline(in, line); ++i) {
  }
  if (!in) return;
  std::fprintf(stderr, "  %5d | %s\n", d.loc.line, line.c_str());
  if (d.loc.column > 0) std::fprintf(stderr, "        | %*s^\n", d.loc.column - 1, "");
}

int report_config_error(const ConfigurationError& e) {
  for (const auto& d : e.diagnostics()) print_diagnostic(d);
  std::fprintf(stderr, "%zu error%s; nothing was run.\n", e.diagnostics().size(),
               e.diagnostics().size() == 1 ? "" : "s");
  return kExitInvalid;
}

std::string note_text(const Diagnostic& n) {
  return n.loc.str() + ": note: " + n.key_path + ": " + n.message;
}

fs::path data_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return exe.parent_path().parent_path() / "share" / "amflow";
}

// Plots are drawn by report.py (in the data folder) with Debian's matplotlib.
int draw_plots(const fs::path& dir) {
  const fs::path script = data_dir() / "report.py";
  if (!fs::exists(script)) {
    std::fprintf(stderr, "error: report.py not found (looked for %s)\n", script.c_str());
    return kExitInvalid;
  }
  const char* py = std::getenv("AMFLOW_PYTHON");
  const std::string cmd = std::string(py ? py : "/usr/bin/python3") + " '" + script.string() +
                          "' '" + dir.string() + "'";
  const int st = std::system(cmd.c_str());
  if (WIFEXITED(st) && WEXITSTATUS(st) == 2) return kExitInvalid;  // the script said why
  if (st != 0) {
    std::fprintf(stderr, "error: plotting failed (%s); it needs Debian's python3-matplotlib\n",
                 cmd.c_str());
    return kExitRunFailed;
  }
  return kExitOk;
}

namespace {

const SinkCatalog& sink_catalog() {
  static const SinkCatalog cat = find_sinks(PluginRegistry::default_search_path({}));
  return cat;
}

// The sink and option a token names: "--bag" -> (bag, ""), "--bag-topics"
// -> (bag, topics); null if no sink has that name.
const PluginSink* sink_of(const std::string& flag, std::string* option) {
  for (const PluginSink& s : sink_catalog().sinks) {
    if (flag == s.name) {
      option->clear();
      return &s;
    }
    if (flag.rfind(s.name + "-", 0) == 0) {
      *option = flag.substr(s.name.size() + 1);
      return &s;
    }
  }
  return nullptr;
}

std::vector<std::string> sink_flags() {
  std::vector<std::string> names;
  for (const PluginSink& s : sink_catalog().sinks) {
    names.push_back("--" + s.name);
    for (const ParamSpec& o : s.spec.options()) names.push_back("--" + s.name + "-" + o.name);
  }
  return names;
}

}  // namespace

SinkArgs parse_sink_args(const std::vector<std::string>& extras) {
  SinkArgs out;
  std::map<std::string, std::map<std::string, std::string>> options;
  std::vector<std::string> on;
  for (std::size_t i = 0; i < extras.size(); ++i) {
    const std::string& tok = extras[i];
    const auto eq = tok.find('=');
    const std::string flag = tok.rfind("--", 0) == 0 ? tok.substr(2, eq - 2) : "";
    std::string option;
    const PluginSink* s = flag.empty() ? nullptr : sink_of(flag, &option);
    if (!s) {
      std::vector<std::string> names = sink_flags();
      throw std::invalid_argument(
          "unknown argument '" + tok + "'" + did_you_mean(tok.substr(0, eq), names) +
          (names.empty() ? "" : "; options of plugins' sinks: " + join(names)));
    }
    out.tokens.push_back(tok);
    if (option.empty()) {
      if (eq != std::string::npos)
        throw std::invalid_argument("--" + s->name + " takes no value ('" + tok + "')");
      if (std::find(on.begin(), on.end(), s->name) == on.end()) on.push_back(s->name);
      continue;
    }
    const auto& declared = s->spec.options();
    const auto spec = std::find_if(declared.begin(), declared.end(),
                                   [&](const ParamSpec& o) { return o.name == option; });
    if (spec == declared.end()) {
      std::vector<std::string> names = sink_flags();
      throw std::invalid_argument("unknown argument '" + tok + "'" +
                                  did_you_mean(tok.substr(0, eq), names) +
                                  "; options of plugins' sinks: " + join(names));
    }
    std::string value;
    if (eq != std::string::npos) {
      value = tok.substr(eq + 1);
    } else if (i + 1 < extras.size()) {
      value = extras[++i];
      out.tokens.push_back(value);
    } else {
      throw std::invalid_argument("--" + flag + " needs a value");
    }
    if (!spec->choices.empty() &&
        std::find(spec->choices.begin(), spec->choices.end(), value) == spec->choices.end())
      throw std::invalid_argument("--" + flag + ": '" + value + "' is not one of " +
                                  join(spec->choices));
    options[s->name][option] = value;
  }
  for (const auto& [name, opts] : options)
    if (std::find(on.begin(), on.end(), name) == on.end())
      throw std::invalid_argument("--" + name + "-" + opts.begin()->first + " needs --" + name);
  for (const std::string& name : on) out.sinks.emplace_back(name, options[name]);
  return out;
}

std::string sink_help() {
  std::string s = "Sinks from plugins (each --NAME turns one on):";
  if (sink_catalog().sinks.empty()) return s + " none found (see `amflow plugins`)";
  for (const PluginSink& k : sink_catalog().sinks) {
    s += "\n  --" + k.name + "  " + k.spec.doc() + " [plugin " + k.plugin + "]";
    for (const ParamSpec& o : k.spec.options())
      s += "\n    --" + k.name + "-" + o.name + " " +
           (o.choices.empty() ? "TEXT" : "{" + join(o.choices) + "}") + "  " + o.doc +
           (o.default_value && !std::get<std::string>(*o.default_value).empty()
                ? " (default " + std::get<std::string>(*o.default_value) + ")"
                : "");
  }
  return s;
}

}  // namespace amflow::cli
