#include "amflow/framework/compare.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "amflow/framework/diagnostics.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/stats.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace amflow {

namespace {

Loc cli_loc(const std::string& what) {
  return Loc{std::make_shared<const std::string>(what), 0, 0};
}

std::vector<std::string> split_top_level(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char c : s) {
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == sep && depth == 0) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

struct Job {
  std::size_t variant;
  std::uint64_t seed;
  fs::path dir;
  int status = -1;
  double seconds = 0;
};

std::string stamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::ostringstream os;
  os << std::put_time(&tm, "%Y%m%d-%H%M%S");
  return os.str();
}

std::string fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

bool is_binary(const std::vector<double>& v) {
  bool any = false;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    if (x != 0.0 && x != 1.0) return false;
    any = true;
  }
  return any;
}

}  // namespace

CompareVariant parse_adhoc_variant(const std::string& spec) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos || colon == 0)
    throw ConfigurationError(
        cli_loc("--variant " + spec), "",
        "expected NAME:KEY=VALUE[,KEY=VALUE...], e.g. ik:nodes.controller.type=ik_controller");
  CompareVariant v;
  v.name = spec.substr(0, colon);
  v.from_pipeline = false;
  for (const auto& kv : split_top_level(spec.substr(colon + 1), ',')) {
    if (kv.find('=') == std::string::npos || kv.front() == '=')
      throw ConfigurationError(cli_loc("--variant " + spec), "",
                               "override '" + kv + "' is not KEY=VALUE");
    v.sets.push_back(kv);
  }
  return v;
}

namespace {

// ------------------------------------------------------------ planning

/// What a comparison runs: the variants, the paired seeds, the folder, and
/// one job per (seed, variant).
struct Plan {
  PipelineConfig base;
  std::vector<CompareVariant> variants;
  std::uint64_t seed0 = 0;
  std::size_t nseeds = 0;
  fs::path dir;
  std::vector<Job> jobs;
};

/// The variants to compare: the pipeline's (all, or those of --variants),
/// then the ad-hoc ones. @throws ConfigurationError for an unknown or
/// repeated name, or fewer than two.
std::vector<CompareVariant> select_variants(const CompareOptions& opts,
                                            const PipelineConfig& base) {
  std::vector<CompareVariant> variants;
  std::vector<std::string> known;
  for (const auto& v : base.variants) known.push_back(v.name);
  if (opts.only.empty() && opts.adhoc.empty()) {
    for (const auto& n : known) variants.push_back({n, true, {}});
  }
  for (const auto& n : opts.only) {
    if (std::find(known.begin(), known.end(), n) == known.end())
      throw ConfigurationError(cli_loc("--variants"), "",
                               "unknown variant '" + n + "'" + did_you_mean(n, known) +
                                   "; defined: " + (known.empty() ? "(none)" : join(known)));
    variants.push_back({n, true, {}});
  }
  for (const auto& spec : opts.adhoc) variants.push_back(parse_adhoc_variant(spec));
  if (variants.size() < 2)
    throw ConfigurationError(cli_loc(opts.pipeline.string()), "variants",
                             "a comparison needs at least two variants; the pipeline defines " +
                                 std::to_string(known.size()) +
                                 (known.empty() ? "" : " (" + join(known) + ")") +
                                 "; add some with --variant NAME:KEY=VALUE,...");
  std::set<std::string> names;
  for (const auto& v : variants)
    if (!names.insert(v.name).second)
      throw ConfigurationError(cli_loc("--variant"), "", "variant '" + v.name + "' given twice");
  return variants;
}

/// Each variant's pipeline must load and resolve; every variant's errors
/// are reported together. @throws ConfigurationError
void check_variants_resolve(const CompareOptions& opts,
                            const std::vector<CompareVariant>& variants) {
  std::vector<Diagnostic> diags;
  for (const auto& v : variants) {
    LoadOptions lo{opts.sets, v.from_pipeline ? v.name : "", std::nullopt};
    for (const auto& s : v.sets) lo.sets.push_back(s);
    try {
      prepare_pipeline(opts.pipeline, lo);
    } catch (const ConfigurationError& e) {
      for (auto d : e.diagnostics()) {
        d.message = "variant '" + v.name + "': " + d.message;
        diags.push_back(std::move(d));
      }
    }
  }
  if (!diags.empty()) throw ConfigurationError(sorted_diagnostics(std::move(diags)));
}

/// A new folder <out_root>/<name>/compare-<time>[-i].
fs::path make_compare_dir(const fs::path& out_root, const std::string& name) {
  fs::path dir = out_root / name / ("compare-" + stamp_now());
  for (int i = 2; fs::exists(dir); ++i)
    dir = out_root / name / ("compare-" + stamp_now() + "-" + std::to_string(i));
  fs::create_directories(dir);
  return dir;
}

/// Validates everything before the first run, then creates the folder and
/// lists the jobs. Paired design: every variant runs every seed.
Plan plan_comparison(const CompareOptions& opts) {
  Plan p;
  p.base = load_pipeline(opts.pipeline, LoadOptions{opts.sets, "", std::nullopt});
  p.variants = select_variants(opts, p.base);
  check_variants_resolve(opts, p.variants);
  if (opts.seeds < 1) throw ConfigurationError(cli_loc("--seeds"), "", "need at least one seed");
  p.seed0 = opts.first_seed ? *opts.first_seed : p.base.clock.seed;
  p.nseeds = static_cast<std::size_t>(opts.seeds);
  p.dir = make_compare_dir(opts.out_root, p.base.name);
  for (int s = 0; s < opts.seeds; ++s)
    for (std::size_t v = 0; v < p.variants.size(); ++v) {
      Job j;
      j.variant = v;
      j.seed = p.seed0 + static_cast<std::uint64_t>(s);
      j.dir = p.dir / p.variants[v].name / ("seed" + std::to_string(j.seed));
      p.jobs.push_back(j);
    }
  return p;
}

// ------------------------------------------------------------ running

/// Starts `amflow run` for one job, its output into <job dir>/output.txt.
pid_t launch_run(const CompareOptions& opts, const CompareVariant& v, const Job& j) {
  fs::create_directories(j.dir);
  std::vector<std::string> args = {opts.exe.string(), "run",         opts.pipeline.string(),
                                   "--quiet",         "--seed",      std::to_string(j.seed),
                                   "--run-dir",       j.dir.string()};
  if (v.from_pipeline) {
    args.push_back("--variant");
    args.push_back(v.name);
  }
  for (const auto& s : opts.sets) args.insert(args.end(), {"--set", s});
  for (const auto& s : v.sets) args.insert(args.end(), {"--set", s});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string out = (j.dir / "output.txt").string();
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

/// Runs the jobs, at most opts.jobs at a time, filling in their exit status
/// and wall time; returns how many failed. A run that rejects its input (exit
/// status 2) stops the pool. @throws ConfigurationError then
std::size_t run_pool(const CompareOptions& opts, const std::vector<CompareVariant>& variants,
                     std::vector<Job>& jobs) {
  const bool tty = opts.progress && isatty(STDERR_FILENO);
  std::map<pid_t, std::pair<std::size_t, std::chrono::steady_clock::time_point>> running;
  std::size_t next = 0, done = 0, failed = 0;
  const int jobs_max = std::max(1, opts.jobs);
  while (done < jobs.size()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < jobs_max) {
      const std::size_t i = next++;
      const pid_t pid = launch_run(opts, variants[jobs[i].variant], jobs[i]);
      running[pid] = {i, std::chrono::steady_clock::now()};
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, 0);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    Job& j = jobs[it->second.first];
    j.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    j.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.second).count();
    running.erase(it);
    ++done;
    if (j.status != 0) ++failed;
    if (opts.progress) {
      std::fprintf(stderr, "%s  [%3zu/%zu] %-6s %-12s seed %-6llu %6.1f s%s", tty ? "\r" : "", done,
                   jobs.size(), j.status == 0 ? "ok" : "FAILED", variants[j.variant].name.c_str(),
                   static_cast<unsigned long long>(j.seed), j.seconds, tty ? "" : "\n");
      if (j.status != 0 && tty)
        std::fprintf(stderr, "\n    see %s\n", (j.dir / "output.txt").c_str());
      std::fflush(stderr);
    }
    if (j.status == 2) {
      for (auto& [p, _] : running) kill(p, SIGTERM);
      throw ConfigurationError(
          cli_loc((j.dir / "output.txt").string()), "",
          "run of variant '" + variants[j.variant].name + "' rejected its input; see that file");
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  return failed;
}

// ------------------------------------------------------------ collecting

/// The runs' metrics: values[variant][metric][seed index] (NaN where a run
/// wrote no value), and the metric names in table order.
struct Metrics {
  std::vector<std::map<std::string, std::vector<double>>> values;
  std::vector<std::string> order;  ///< metrics first, the engine's bookkeeping last
};

Metrics collect_metrics(const Plan& plan) {
  const auto& jobs = plan.jobs;
  std::vector<nlohmann::json> per_job(jobs.size(), nlohmann::json::object());
  std::set<std::string> keys;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    std::ifstream f(jobs[i].dir / "metrics.json");
    try {
      if (f) f >> per_job[i];
    } catch (const nlohmann::json::exception&) {
      per_job[i] = nlohmann::json::object();  // a run that died mid-write counts as no values
    }
    for (auto it = per_job[i].begin(); it != per_job[i].end(); ++it) keys.insert(it.key());
  }
  Metrics m;
  m.values.resize(plan.variants.size());
  for (auto& v : m.values)
    for (const auto& k : keys) v[k].assign(plan.nseeds, std::nan(""));
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const std::size_t s = static_cast<std::size_t>(jobs[i].seed - plan.seed0);
    for (auto it = per_job[i].begin(); it != per_job[i].end(); ++it)
      if (it->is_number()) m.values[jobs[i].variant][it.key()][s] = it->get<double>();
  }
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) != 0) m.order.push_back(k);
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) == 0) m.order.push_back(k);
  return m;
}

// ------------------------------------------------------------ summarizing

nlohmann::ordered_json summary_json(const stats::Summary& s) {
  nlohmann::ordered_json j;
  j["n"] = s.n;
  j["mean"] = std::isfinite(s.mean) ? nlohmann::json(s.mean) : nlohmann::json();
  j["std"] = std::isfinite(s.std) ? nlohmann::json(s.std) : nlohmann::json();
  j["ci95"] = {std::isfinite(s.ci_low) ? nlohmann::json(s.ci_low) : nlohmann::json(),
               std::isfinite(s.ci_high) ? nlohmann::json(s.ci_high) : nlohmann::json()};
  j["min"] = std::isfinite(s.min) ? nlohmann::json(s.min) : nlohmann::json();
  j["max"] = std::isfinite(s.max) ? nlohmann::json(s.max) : nlohmann::json();
  return j;
}

/// A 0/1 metric (not the engine's) is reported as a rate too.
bool is_rate(const std::string& key, const std::vector<double>& v) {
  return is_binary(v) && key.rfind("engine.", 0) != 0;
}

/// One variant's entry of compare.json: its overrides, runs and metrics.
nlohmann::ordered_json variant_json(const Plan& plan, const Metrics& m, std::size_t v) {
  nlohmann::ordered_json vj;
  vj["name"] = plan.variants[v].name;
  vj["overrides"] = plan.variants[v].from_pipeline ? nlohmann::json("pipeline variant")
                                                   : nlohmann::json(plan.variants[v].sets);
  vj["runs"] = nlohmann::json::array();
  for (const auto& j : plan.jobs)
    if (j.variant == v)
      vj["runs"].push_back({{"seed", j.seed},
                            {"exit_status", j.status},
                            {"dir", fs::relative(j.dir, plan.dir).string()}});
  nlohmann::ordered_json mj;
  for (const auto& k : m.order) {
    const auto& values = m.values[v].at(k);
    auto sj = summary_json(stats::summarize(values));
    nlohmann::json vals = nlohmann::json::array();
    for (double x : values) vals.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
    sj["values"] = vals;
    if (is_rate(k, values)) {
      std::size_t ones = 0, n = 0;
      for (double x : values)
        if (std::isfinite(x)) {
          ++n;
          ones += x == 1.0;
        }
      double lo, hi;
      stats::wilson_interval(ones, n, &lo, &hi);
      sj["rate"] = {{"k", ones}, {"n", n}, {"wilson95", {lo, hi}}};
    }
    mj[k] = sj;
  }
  vj["metrics"] = mj;
  return vj;
}

/// compare.json: per-variant summaries, and paired differences against the
/// first variant (the baseline).
nlohmann::ordered_json comparison_json(const Plan& plan, const Metrics& m) {
  nlohmann::ordered_json out;
  out["pipeline"] = plan.base.file.string();
  out["name"] = plan.base.name;
  out["seeds"] = nlohmann::json::array();
  for (std::size_t s = 0; s < plan.nseeds; ++s) out["seeds"].push_back(plan.seed0 + s);
  out["variants"] = nlohmann::json::array();
  for (std::size_t v = 0; v < plan.variants.size(); ++v)
    out["variants"].push_back(variant_json(plan, m, v));
  out["paired"] = nlohmann::json::array();
  for (std::size_t v = 1; v < plan.variants.size(); ++v) {
    nlohmann::ordered_json pj;
    pj["baseline"] = plan.variants[0].name;
    pj["variant"] = plan.variants[v].name;
    nlohmann::ordered_json mj;
    for (const auto& k : m.order) {
      const auto t = stats::paired_t_test(m.values[0].at(k), m.values[v].at(k));
      auto sj = summary_json(t.diff);
      sj["t"] = std::isfinite(t.t) ? nlohmann::json(t.t) : nlohmann::json();
      sj["p_value"] = t.p_value;
      mj[k] = sj;
    }
    pj["metrics"] = mj;
    out["paired"].push_back(pj);
  }
  return out;
}

/// compare.md: the table of every variant's metrics, then one paired table
/// per variant against the baseline.
std::string comparison_markdown(const Plan& plan, const Metrics& m, std::size_t failed) {
  const auto& variants = plan.variants;
  const std::size_t nseeds = plan.nseeds;
  std::ostringstream md;
  md << "# Comparison: " << plan.base.name << "\n\n"
     << "Pipeline `" << plan.base.file.string() << "`, " << variants.size() << " variants x "
     << nseeds << " paired seeds (" << plan.seed0 << " to " << plan.seed0 + nseeds - 1 << "), "
     << failed << " failed runs.\n\n";
  md << "| metric |";
  for (const auto& v : variants) md << " " << v.name << " |";
  md << "\n| --- |";
  for (std::size_t v = 0; v < variants.size(); ++v) md << " --- |";
  md << "\n";
  for (const auto& k : m.order) {
    md << "| " << k << " |";
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const auto& values = m.values[v].at(k);
      const auto s = stats::summarize(values);
      if (is_rate(k, values)) {
        std::size_t ones = 0;
        for (double x : values) ones += x == 1.0;
        double lo, hi;
        stats::wilson_interval(ones, s.n, &lo, &hi);
        md << " " << ones << "/" << s.n << " [" << fmt(lo, 2) << ", " << fmt(hi, 2) << "] |";
      } else {
        md << " " << fmt(s.mean) << " ± " << fmt(s.std, 2) << " [" << fmt(s.ci_low) << ", "
           << fmt(s.ci_high) << "] |";
      }
    }
    md << "\n";
  }
  md << "\nCells: mean ± sample std [95% t confidence interval of the mean]; for 0/1 metrics, "
        "successes/runs [95% Wilson interval].\n";
  for (std::size_t v = 1; v < variants.size(); ++v) {
    md << "\n## " << variants[v].name << " − " << variants[0].name << " (paired by seed)\n\n"
       << "| metric | mean difference | 95% CI | t | p (two-sided) |\n| --- | --- | --- | --- | "
          "--- |\n";
    for (const auto& k : m.order) {
      const auto t = stats::paired_t_test(m.values[0].at(k), m.values[v].at(k));
      if (t.n < 2) continue;
      md << "| " << k << " | " << fmt(t.diff.mean) << " | [" << fmt(t.diff.ci_low) << ", "
         << fmt(t.diff.ci_high) << "] | " << fmt(t.t, 3) << " | " << fmt(t.p_value, 3)
         << (t.p_value < 0.05 ? " *" : "") << " |\n";
    }
    md << "\n`*`: significant at the 5% level (paired t-test over " << nseeds << " seeds).\n";
  }
  return md.str();
}

}  // namespace

int run_compare(const CompareOptions& opts, fs::path* folder) {
  Plan plan = plan_comparison(opts);  // everything validated before the first run
  if (folder) *folder = plan.dir;
  const std::size_t failed = run_pool(opts, plan.variants, plan.jobs);
  const Metrics metrics = collect_metrics(plan);
  std::ofstream(plan.dir / "compare.json") << comparison_json(plan, metrics).dump(2) << "\n";
  std::ofstream(plan.dir / "compare.md") << comparison_markdown(plan, metrics, failed);
  return failed ? 1 : 0;
}

}  // namespace amflow
