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

int run_compare(const CompareOptions& opts, fs::path* folder) {
  // Everything is validated before the first run: each variant's pipeline
  // must load and resolve.
  const PipelineConfig base =
      load_pipeline(opts.pipeline, LoadOptions{opts.sets, "", std::nullopt});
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
  for (const auto& v : variants) {
    LoadOptions lo{opts.sets, v.from_pipeline ? v.name : "", std::nullopt};
    for (const auto& s : v.sets) lo.sets.push_back(s);
    const PipelineConfig cfg = load_pipeline(opts.pipeline, lo);
    PluginRegistry reg(PluginRegistry::default_search_path(cfg.file.parent_path()));
    resolve_graph(cfg, reg);
  }
  if (opts.seeds < 1) throw ConfigurationError(cli_loc("--seeds"), "", "need at least one seed");
  const std::uint64_t seed0 =
      opts.first_seed >= 0 ? static_cast<std::uint64_t>(opts.first_seed) : base.clock.seed;

  fs::path dir = opts.out_root / base.name / ("compare-" + stamp_now());
  for (int i = 2; fs::exists(dir); ++i)
    dir = opts.out_root / base.name / ("compare-" + stamp_now() + "-" + std::to_string(i));
  fs::create_directories(dir);
  if (folder) *folder = dir;

  // Paired design: every variant runs every seed.
  std::vector<Job> jobs;
  for (int s = 0; s < opts.seeds; ++s)
    for (std::size_t v = 0; v < variants.size(); ++v) {
      Job j;
      j.variant = v;
      j.seed = seed0 + static_cast<std::uint64_t>(s);
      j.dir = dir / variants[v].name / ("seed" + std::to_string(j.seed));
      jobs.push_back(j);
    }

  const bool tty = opts.progress && isatty(STDERR_FILENO);
  std::map<pid_t, std::pair<std::size_t, std::chrono::steady_clock::time_point>> running;
  std::size_t next = 0, done = 0, failed = 0;
  auto launch = [&](std::size_t i) {
    Job& j = jobs[i];
    fs::create_directories(j.dir);
    std::vector<std::string> args = {opts.exe.string(), "run",         opts.pipeline.string(),
                                     "--quiet",         "--seed",      std::to_string(j.seed),
                                     "--run-dir",       j.dir.string()};
    const auto& v = variants[j.variant];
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
    running[pid] = {i, std::chrono::steady_clock::now()};
  };
  const int jobs_max = std::max(1, opts.jobs);
  while (done < jobs.size()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < jobs_max) launch(next++);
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

  // Collect metrics: value[variant][metric][seed index] (NaN where a run
  // wrote no value).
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
  const std::size_t nseeds = static_cast<std::size_t>(opts.seeds);
  std::vector<std::map<std::string, std::vector<double>>> values(variants.size());
  for (auto& v : values)
    for (const auto& k : keys) v[k].assign(nseeds, std::nan(""));
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const std::size_t s = static_cast<std::size_t>(jobs[i].seed - seed0);
    for (auto it = per_job[i].begin(); it != per_job[i].end(); ++it)
      if (it->is_number()) values[jobs[i].variant][it.key()][s] = it->get<double>();
  }
  // Metrics first, the engine's bookkeeping last.
  std::vector<std::string> order;
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) != 0) order.push_back(k);
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) == 0) order.push_back(k);

  nlohmann::ordered_json out;
  out["pipeline"] = base.file.string();
  out["name"] = base.name;
  out["seeds"] = nlohmann::json::array();
  for (std::size_t s = 0; s < nseeds; ++s) out["seeds"].push_back(seed0 + s);
  out["variants"] = nlohmann::json::array();
  auto summary_json = [](const stats::Summary& s) {
    nlohmann::ordered_json j;
    j["n"] = s.n;
    j["mean"] = std::isfinite(s.mean) ? nlohmann::json(s.mean) : nlohmann::json();
    j["std"] = std::isfinite(s.std) ? nlohmann::json(s.std) : nlohmann::json();
    j["ci95"] = {std::isfinite(s.ci_low) ? nlohmann::json(s.ci_low) : nlohmann::json(),
                 std::isfinite(s.ci_high) ? nlohmann::json(s.ci_high) : nlohmann::json()};
    j["min"] = std::isfinite(s.min) ? nlohmann::json(s.min) : nlohmann::json();
    j["max"] = std::isfinite(s.max) ? nlohmann::json(s.max) : nlohmann::json();
    return j;
  };
  for (std::size_t v = 0; v < variants.size(); ++v) {
    nlohmann::ordered_json vj;
    vj["name"] = variants[v].name;
    vj["overrides"] = variants[v].from_pipeline ? nlohmann::json("pipeline variant")
                                                : nlohmann::json(variants[v].sets);
    vj["runs"] = nlohmann::json::array();
    for (const auto& j : jobs)
      if (j.variant == v)
        vj["runs"].push_back({{"seed", j.seed},
                              {"exit_status", j.status},
                              {"dir", fs::relative(j.dir, dir).string()}});
    nlohmann::ordered_json mj;
    for (const auto& k : order) {
      auto sj = summary_json(stats::summarize(values[v][k]));
      nlohmann::json vals = nlohmann::json::array();
      for (double x : values[v][k])
        vals.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
      sj["values"] = vals;
      if (is_binary(values[v][k]) && k.rfind("engine.", 0) != 0) {
        std::size_t ones = 0, n = 0;
        for (double x : values[v][k])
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
    out["variants"].push_back(vj);
  }
  // Paired differences against the first variant (the baseline).
  out["paired"] = nlohmann::json::array();
  for (std::size_t v = 1; v < variants.size(); ++v) {
    nlohmann::ordered_json pj;
    pj["baseline"] = variants[0].name;
    pj["variant"] = variants[v].name;
    nlohmann::ordered_json mj;
    for (const auto& k : order) {
      const auto t = stats::paired_t_test(values[0][k], values[v][k]);
      auto sj = summary_json(t.diff);
      sj["t"] = std::isfinite(t.t) ? nlohmann::json(t.t) : nlohmann::json();
      sj["p_value"] = t.p_value;
      mj[k] = sj;
    }
    pj["metrics"] = mj;
    out["paired"].push_back(pj);
  }
  std::ofstream(dir / "compare.json") << out.dump(2) << "\n";

  std::ostringstream md;
  md << "# Comparison: " << base.name << "\n\n"
     << "Pipeline `" << base.file.string() << "`, " << variants.size() << " variants x " << nseeds
     << " paired seeds (" << seed0 << " to " << seed0 + nseeds - 1 << "), " << failed
     << " failed runs.\n\n";
  md << "| metric |";
  for (const auto& v : variants) md << " " << v.name << " |";
  md << "\n| --- |";
  for (std::size_t v = 0; v < variants.size(); ++v) md << " --- |";
  md << "\n";
  for (const auto& k : order) {
    md << "| " << k << " |";
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const auto s = stats::summarize(values[v][k]);
      if (is_binary(values[v][k]) && k.rfind("engine.", 0) != 0) {
        std::size_t ones = 0;
        for (double x : values[v][k]) ones += x == 1.0;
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
    for (const auto& k : order) {
      const auto t = stats::paired_t_test(values[0][k], values[v][k]);
      if (t.n < 2) continue;
      md << "| " << k << " | " << fmt(t.diff.mean) << " | [" << fmt(t.diff.ci_low) << ", "
         << fmt(t.diff.ci_high) << "] | " << fmt(t.t, 3) << " | " << fmt(t.p_value, 3)
         << (t.p_value < 0.05 ? " *" : "") << " |\n";
    }
    md << "\n`*`: significant at the 5% level (paired t-test over " << nseeds << " seeds).\n";
  }
  std::ofstream(dir / "compare.md") << md.str();
  return failed ? 1 : 0;
}

}  // namespace amflow
