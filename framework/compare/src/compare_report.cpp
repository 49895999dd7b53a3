// `amflow compare`, summarising: the runs' metrics (from their folders),
// the paired test that fits each metric, compare.json and compare.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "amflow/framework/provenance.hpp"
#include "amflow/framework/stats.hpp"
#include "compare_internal.hpp"

namespace amflow::cmp {

std::string fmt(double v, int prec) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

std::vector<std::string> output_tail(const fs::path& file, std::size_t keep) {
  std::ifstream f(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(f, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (line.size() > 240) line = line.substr(0, 240) + "...";
    lines.push_back(line);
  }
  if (lines.size() > keep) lines.erase(lines.begin(), lines.end() - static_cast<long>(keep));
  return lines;
}

namespace {

// ------------------------------------------------------------ collecting

/// The runs' metrics: values[variant][metric][seed index] (NaN where a run
/// wrote no value), and the metric names in table order.
struct Metrics {
  std::vector<std::map<std::string, std::vector<double>>> values;
  std::vector<std::string> order;     ///< metrics first, the engine's bookkeeping last
  std::vector<bool> wrote;            ///< per job: a readable metrics.json
  std::vector<std::size_t> failed;    ///< jobs that failed: exit status != 0 or no metrics.json
  std::set<std::string> binary_task;  ///< 0/1 task metrics, failed runs counted as 0
  std::vector<std::string> tested;    ///< the metrics tested and tabled (--metrics, or all)
};

Metrics collect_metrics(const Plan& plan) {
  const auto& jobs = plan.jobs;
  std::vector<nlohmann::json> per_job(jobs.size(), nlohmann::json::object());
  std::set<std::string> keys;
  Metrics m;
  m.wrote.assign(jobs.size(), false);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    std::ifstream f(jobs[i].dir / "metrics.json");
    try {
      if (f) {
        f >> per_job[i];
        m.wrote[i] = per_job[i].is_object();
      }
    } catch (const nlohmann::json::exception&) {
      per_job[i] = nlohmann::json::object();  // a run that died mid-write counts as no values
    }
    if (!per_job[i].is_object()) per_job[i] = nlohmann::json::object();
    for (auto it = per_job[i].begin(); it != per_job[i].end(); ++it) keys.insert(it.key());
    if (jobs[i].status != 0 || !m.wrote[i]) m.failed.push_back(i);
  }
  m.values.resize(plan.variants.size());
  for (auto& v : m.values)
    for (const auto& k : keys) v[k].assign(plan.nseeds, std::nan(""));
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const std::size_t s = static_cast<std::size_t>(jobs[i].seed - plan.seed0);
    for (auto it = per_job[i].begin(); it != per_job[i].end(); ++it)
      if (it->is_number()) m.values[jobs[i].variant][it.key()][s] = it->get<double>();
  }
  // A failed run is a failure of the task: 0 for every 0/1 task metric (0/1
  // in all the runs that wrote it), at its seed, so the pairing is kept.
  for (const auto& k : keys) {
    if (k.rfind("engine.", 0) == 0) continue;
    std::vector<double> all;
    for (const auto& v : m.values) all.insert(all.end(), v.at(k).begin(), v.at(k).end());
    if (!stats::is_binary(all)) continue;
    m.binary_task.insert(k);
    for (std::size_t i : m.failed)
      m.values[jobs[i].variant][k][static_cast<std::size_t>(jobs[i].seed - plan.seed0)] = 0.0;
  }
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) != 0) m.order.push_back(k);
  for (const auto& k : keys)
    if (k.rfind("engine.", 0) == 0) m.order.push_back(k);
  // The metrics tested (and in compare.md's tables): those --metrics names,
  // in its order, or all.
  for (const auto& k : plan.focus)
    if (!keys.count(k))
      throw ConfigurationError(cli_loc("--metrics"), "",
                               "no run wrote metric '" + k + "'" + did_you_mean(k, m.order) +
                                   " (the runs wrote: " + join(m.order) +
                                   "). The runs are kept: summarise with amflow compare " +
                                   plan.dir.string() + " --summary-only --metrics ...");
  m.tested = plan.focus.empty() ? m.order : plan.focus;
  return m;
}

// ------------------------------------------------------------ testing

/// One metric of one comparison (a variant against the baseline): the
/// paired differences, the test that fits them, and its numbers.
struct MetricTest {
  std::string key;
  bool binary = false;  ///< every value of both variants is 0 or 1
  std::size_t n = 0;    ///< paired seeds (both values finite)
  stats::Summary diff;
  stats::Interval boot;
  enum class Kind { kNone, kPairedT, kMcNemar } kind = Kind::kNone;
  std::string why_not;  ///< kNone: why there is no test, in words
  stats::PairedTest t;
  stats::Wilcoxon w;
  stats::McNemar mc;
  double p = std::nan(""), p_holm = std::nan(""), w_holm = std::nan("");
  double seeds80 = std::nan("");
};

constexpr double kAlpha = 0.05;

std::vector<MetricTest> test_pair(const Metrics& m, std::size_t v) {
  std::vector<MetricTest> out;
  for (const auto& k : m.tested) {
    const auto& a = m.values[0].at(k);
    const auto& b = m.values[v].at(k);
    MetricTest r;
    r.key = k;
    std::vector<double> both = a;
    both.insert(both.end(), b.begin(), b.end());
    r.binary = stats::is_binary(both);
    const auto d = stats::paired_differences(a, b);
    r.n = d.size();
    r.diff = stats::summarize(d);
    r.boot = stats::bootstrap_mean_ci(d);
    r.t = stats::paired_t_test(a, b);
    r.w = stats::wilcoxon_signed_rank(a, b);
    r.mc = stats::mcnemar_exact(a, b);
    if (r.n < 2) {
      r.why_not = "fewer than two paired seeds: nothing to test";
    } else if (stats::is_constant(d) && d.front() == 0.0) {
      r.why_not = "identical on every seed";
    } else if (stats::is_constant(d)) {
      r.why_not = "the same difference (" + std::string(d.front() > 0 ? "+" : "") + fmt(d.front()) +
                  ") on every seed: no randomness to test";
    } else if (r.binary) {
      r.kind = MetricTest::Kind::kMcNemar;
      r.p = r.mc.p_value;
      const double nn = static_cast<double>(r.mc.n);
      r.seeds80 = stats::seeds_for_power_mcnemar(static_cast<double>(r.mc.b) / nn,
                                                 static_cast<double>(r.mc.c) / nn, kAlpha, 0.8);
    } else {
      r.kind = MetricTest::Kind::kPairedT;
      r.p = r.t.p_value;
      r.seeds80 = stats::seeds_for_power_paired_t(r.diff.mean, r.diff.std, kAlpha, 0.8);
    }
    out.push_back(std::move(r));
  }
  // Holm across the metrics of this comparison that have a test.
  std::vector<double> p, pw;
  for (const auto& r : out) {
    p.push_back(r.p);
    pw.push_back(r.kind == MetricTest::Kind::kPairedT ? r.w.p_value : std::nan(""));
  }
  const auto ph = stats::holm_adjust(p), pwh = stats::holm_adjust(pw);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].p_holm = ph[i];
    out[i].w_holm = pwh[i];
  }
  return out;
}

const char* test_name(const MetricTest& r) {
  switch (r.kind) {
    case MetricTest::Kind::kPairedT:
      return "paired_t";
    case MetricTest::Kind::kMcNemar:
      return "mcnemar_exact";
    case MetricTest::Kind::kNone:
      break;
  }
  return "none";
}

// ------------------------------------------------------------ summarizing

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::ordered_json summary_json(const stats::Summary& s) {
  nlohmann::ordered_json j;
  j["n"] = s.n;
  j["mean"] = num(s.mean);
  j["std"] = num(s.std);
  j["ci95"] = {num(s.ci_low), num(s.ci_high)};
  j["min"] = num(s.min);
  j["max"] = num(s.max);
  return j;
}

/// A 0/1 metric (not the engine's) is reported as a rate too.
bool is_rate(const std::string& key, const std::vector<double>& v) {
  return stats::is_binary(v) && key.rfind("engine.", 0) != 0;
}

std::size_t ones_of(const std::vector<double>& v) {
  std::size_t k = 0;
  for (double x : v) k += x == 1.0;
  return k;
}

/// What made a variant's runs: their provenance.json without the host, one
/// entry per distinct provenance with the seeds it made (one entry when
/// one build on one class of machine made them all), and the hosts.
nlohmann::ordered_json variant_provenance(const Plan& plan, std::size_t v) {
  std::vector<std::pair<nlohmann::ordered_json, std::vector<std::uint64_t>>> groups;
  std::set<std::string> hosts;
  std::vector<std::uint64_t> without;
  for (const auto& j : plan.jobs) {
    if (j.variant != v) continue;
    std::optional<nlohmann::ordered_json> p;
    try {
      p = read_provenance(j.dir);
    } catch (const std::exception&) {
    }
    if (!p) {
      without.push_back(j.seed);
      continue;
    }
    if (p->contains("host") && (*p)["host"].contains("hostname"))
      hosts.insert((*p)["host"]["hostname"].get<std::string>());
    p->erase("host");
    auto it =
        std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == *p; });
    if (it == groups.end()) {
      groups.push_back({*p, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(j.seed);
  }
  nlohmann::ordered_json out;
  out["builds_and_machines"] = groups.size();
  out["hosts"] = hosts;
  out["runs"] = nlohmann::json::array();
  for (const auto& [p, seeds] : groups) {
    nlohmann::ordered_json g = p;
    g["seeds"] = seeds.size() == plan.nseeds ? nlohmann::json("all") : nlohmann::json(seeds);
    out["runs"].push_back(g);
  }
  if (!without.empty()) out["seeds_without_provenance"] = without;
  return out;
}

std::string short_hash(const nlohmann::ordered_json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>().substr(0, 12) : "?";
}

const nlohmann::ordered_json& member(const nlohmann::ordered_json& j, const char* key) {
  static const nlohmann::ordered_json empty = nlohmann::ordered_json::object();
  const auto it = j.find(key);
  return it != j.end() && it->is_object() ? *it : empty;
}

/// compare.md's provenance: the build and machine, then what each variant loaded.
void provenance_markdown(std::ostringstream& md, const Plan& plan) {
  md << "\n## Provenance\n\n";
  std::vector<nlohmann::ordered_json> per;
  for (std::size_t v = 0; v < plan.variants.size(); ++v) per.push_back(variant_provenance(plan, v));
  const nlohmann::ordered_json* first = nullptr;
  for (const auto& p : per)
    if (!p["runs"].empty()) {
      first = &p["runs"][0];
      break;
    }
  if (!first) {
    md << "No run wrote a provenance.json (runs of an amflow before provenance).\n";
    return;
  }
  const auto& a = member(*first, "amflow");
  md << "- amflow " << a.value("version", "?") << ", commit " << short_hash(a, "commit")
     << (a.value("dirty", nlohmann::ordered_json()) == true ? " (dirty)" : "") << ", "
     << a.value("compiler", "?") << " " << a.value("build_type", "") << "\n";
  const auto& c = member(*first, "cpu");
  std::vector<std::string> ext = c.value("vector_extensions", std::vector<std::string>{});
  md << "- CPU: " << c.value("model", "?") << " (" << c.value("arch", "?") << ", "
     << c.value("logical_cpus", 0) << " logical CPUs; " << join(ext, " ") << ")\n";
  const auto& b = member(*first, "blas");
  md << "- BLAS: " << b.value("library", "?");
  if (!b.value("openblas_config", std::string()).empty())
    md << " (" << b.value("openblas_config", std::string()) << ")";
  md << "\n";
  std::set<std::string> hosts;
  for (const auto& p : per)
    for (const auto& h : p["hosts"]) hosts.insert(h.get<std::string>());
  md << "- hosts: " << join(std::vector<std::string>(hosts.begin(), hosts.end())) << "\n";
  for (std::size_t v = 0; v < plan.variants.size(); ++v) {
    const auto& p = per[v];
    md << "- `" << plan.variants[v].name << "`";
    if (p["runs"].empty()) {
      md << ": no provenance\n";
      continue;
    }
    const auto& r = p["runs"][0];
    std::vector<std::string> plugins, files;
    for (const auto& [name, pl] : member(r, "plugins").items())
      plugins.push_back(name + " " + pl.value("version", "?") + " " + short_hash(pl, "sha256"));
    for (const auto& [node, params] : member(r, "files").items())
      for (const auto& [param, f] : params.items())
        files.push_back(node + "." + param + " = " +
                        fs::path(f.value("path", "?")).filename().string() + " " +
                        short_hash(f, "sha256"));
    md << ": plugins " << join(plugins);
    if (!files.empty()) md << "; files " << join(files);
    if (p["builds_and_machines"].get<std::size_t>() > 1)
      md << ". **Its runs come from " << p["builds_and_machines"].get<std::size_t>()
         << " different builds or machine classes** (compare.json lists which seeds each made)";
    if (p.contains("seeds_without_provenance"))
      md << ". " << p["seeds_without_provenance"].size() << " runs wrote no provenance";
    md << "\n";
  }
  md << "\nSHA-256 prefixes; the full hashes and paths are in compare.json "
        "(`variants[].provenance`) and each run's provenance.json.\n";
}

/// One variant's entry of compare.json: its overrides, runs and metrics.
nlohmann::ordered_json variant_json(const Plan& plan, const Metrics& m, std::size_t v) {
  nlohmann::ordered_json vj;
  vj["name"] = plan.variants[v].name;
  vj["pipeline_variant"] = plan.variants[v].pipeline_variant.empty()
                               ? nlohmann::json()
                               : nlohmann::json(plan.variants[v].pipeline_variant);
  vj["overrides"] = plan.variants[v].sets;
  vj["runs"] = nlohmann::json::array();
  for (std::size_t i = 0; i < plan.jobs.size(); ++i) {
    const auto& j = plan.jobs[i];
    if (j.variant != v) continue;
    nlohmann::ordered_json rj = {{"seed", j.seed},
                                 {"exit_status", j.status},
                                 {"dir", fs::relative(j.dir, plan.dir).string()},
                                 {"metrics_json", static_cast<bool>(m.wrote[i])},
                                 {"failed", j.status != 0 || !m.wrote[i]}};
    if (j.timed_out) rj["timed_out"] = true;
    if (!j.lost.empty()) rj["lost"] = j.lost;
    vj["runs"].push_back(rj);
  }
  nlohmann::ordered_json mj;
  for (const auto& k : m.order) {
    const auto& values = m.values[v].at(k);
    auto sj = summary_json(stats::summarize(values));
    nlohmann::json vals = nlohmann::json::array();
    for (double x : values) vals.push_back(num(x));
    sj["values"] = vals;
    if (is_rate(k, values)) {
      const std::size_t n = stats::summarize(values).n, ones = ones_of(values);
      double lo, hi;
      stats::wilson_interval(ones, n, &lo, &hi);
      sj["rate"] = {{"k", ones}, {"n", n}, {"wilson95", {lo, hi}}};
      if (m.binary_task.count(k)) sj["failed_runs_counted_as_0"] = true;
    }
    mj[k] = sj;
  }
  vj["metrics"] = mj;
  vj["provenance"] = variant_provenance(plan, v);
  return vj;
}

nlohmann::ordered_json metric_test_json(const MetricTest& r) {
  auto sj = summary_json(r.diff);  // of variant - baseline
  sj["t"] = num(r.kind == MetricTest::Kind::kPairedT ? r.t.t : std::nan(""));
  sj["p_value"] = num(r.p);  // of the test in "test"; null when there is none
  sj["test"] = test_name(r);
  if (r.kind == MetricTest::Kind::kNone) sj["no_test"] = r.why_not;
  sj["p_holm"] = num(r.p_holm);
  sj["significant"] = std::isfinite(r.p_holm) && r.p_holm < kAlpha;
  sj["bootstrap95"] = {num(r.boot.low), num(r.boot.high)};
  sj["bootstrap"] = {{"method", "percentile"},
                     {"resamples", stats::kBootstrapResamples},
                     {"seed", stats::kBootstrapSeed}};
  if (r.kind == MetricTest::Kind::kPairedT)
    sj["paired_t"] = {{"t", num(r.t.t)}, {"dof", r.t.dof}, {"p_value", num(r.t.p_value)}};
  if (r.kind == MetricTest::Kind::kPairedT)
    sj["wilcoxon"] = {{"n", r.w.n},
                      {"zeros_dropped", r.w.zeros},
                      {"w_plus", r.w.w_plus},
                      {"w_minus", r.w.w_minus},
                      {"statistic", r.w.statistic},
                      {"method", r.w.exact ? "exact" : "normal (tie and continuity corrected)"},
                      {"z", num(r.w.z)},
                      {"p_value", num(r.w.p_value)},
                      {"p_holm", num(r.w_holm)}};
  if (r.binary)
    sj["mcnemar"] = {
        {"n", r.mc.n},
        {"baseline_only", r.mc.b},
        {"variant_only", r.mc.c},
        {"p_value", num(r.kind == MetricTest::Kind::kMcNemar ? r.mc.p_value : std::nan(""))}};
  sj["seeds_for_80_power"] = num(r.seeds80);
  return sj;
}

nlohmann::ordered_json failed_runs_json(const Plan& plan, const Metrics& m) {
  auto out = nlohmann::ordered_json::array();
  for (std::size_t i : m.failed) {
    const auto& j = plan.jobs[i];
    nlohmann::ordered_json fj = {{"variant", plan.variants[j.variant].name},
                                 {"seed", j.seed},
                                 {"exit_status", j.status},
                                 {"metrics_json", static_cast<bool>(m.wrote[i])}};
    if (j.timed_out) fj["timed_out"] = true;
    if (!j.lost.empty()) fj["lost"] = j.lost;
    fj["output"] = fs::relative(output_file(j), plan.dir).string();
    fj["output_tail"] = output_tail(output_file(j));
    out.push_back(fj);
  }
  return out;
}

/// compare.json: per-variant summaries, the failed runs, and the paired
/// tests against the first variant (the baseline).
nlohmann::ordered_json comparison_json(const Plan& plan, const Metrics& m,
                                       const std::vector<std::vector<MetricTest>>& tests) {
  nlohmann::ordered_json out;
  out["pipeline"] = plan.pipeline;
  out["name"] = plan.name;
  out["sets"] = plan.sets;
  if (plan.planned_seeds > plan.nseeds) out["partial_of_seeds"] = plan.planned_seeds;
  out["seeds"] = nlohmann::json::array();
  for (std::size_t s = 0; s < plan.nseeds; ++s) out["seeds"].push_back(plan.seed0 + s);
  out["variants"] = nlohmann::json::array();
  for (std::size_t v = 0; v < plan.variants.size(); ++v)
    out["variants"].push_back(variant_json(plan, m, v));
  out["failed_runs"] = failed_runs_json(plan, m);
  out["statistics"] = {
      {"alpha", kAlpha},
      {"binary", "exact McNemar: p = min(1, 2 P(X <= min(b, c))), X ~ Bin(b + c, 1/2)"},
      {"continuous", "paired t-test; Wilcoxon signed-rank alongside"},
      {"multiple_comparisons", "Holm across the tested metrics of each paired comparison"},
      {"tested_metrics", m.tested},
      {"power",
       "80% power, two-sided alpha 0.05: paired t n = ((z_.975 + z_.8) sd/mean)^2 + "
       "z_.975^2/2; McNemar (Connor 1987) n = (z_.975 sqrt(psi) + z_.8 sqrt(psi - "
       "delta^2))^2 / delta^2"},
      {"docs", "docs/controllers.md#statistics"}};
  out["paired"] = nlohmann::json::array();
  for (std::size_t v = 1; v < plan.variants.size(); ++v) {
    nlohmann::ordered_json pj;
    pj["baseline"] = plan.variants[0].name;
    pj["variant"] = plan.variants[v].name;
    nlohmann::ordered_json mj;
    for (const auto& r : tests[v - 1]) mj[r.key] = metric_test_json(r);
    pj["metrics"] = mj;
    out["paired"].push_back(pj);
  }
  return out;
}

/// A variant's cell: k/n [Wilson] for a 0/1 task metric, else mean ± sd.
std::string value_cell(const std::string& k, const std::vector<double>& values) {
  const auto s = stats::summarize(values);
  if (s.n == 0) return "—";
  std::ostringstream c;
  if (is_rate(k, values)) {
    double lo, hi;
    stats::wilson_interval(ones_of(values), s.n, &lo, &hi);
    c << ones_of(values) << "/" << s.n << " [" << fmt(lo, 2) << ", " << fmt(hi, 2) << "]";
  } else {
    c << fmt(s.mean) << " ± " << fmt(s.std, 2);
  }
  return c.str();
}

std::string signed_fmt(double v) { return (v > 0 ? "+" : "") + fmt(v); }

/// compare.md's head: what was compared, and a warning if it is partial.
void header_markdown(std::ostringstream& md, const Plan& plan, const Metrics& m) {
  const std::size_t nseeds = plan.nseeds;
  md << "# Comparison: " << plan.name << "\n\n"
     << "Pipeline `" << plan.pipeline << "`, " << plan.variants.size() << " variants x " << nseeds
     << " paired seeds (" << plan.seed0 << " to " << plan.seed0 + nseeds - 1 << "), "
     << m.failed.size() << " failed runs.\n\n";
  if (plan.planned_seeds > nseeds)
    md << "**Partial**: the seeds whose runs have all ended, " << nseeds << " of the "
       << plan.planned_seeds << " planned (" << plan.seed0 << " to "
       << plan.seed0 + plan.planned_seeds - 1
       << "); the comparison is still running or was interrupted. Decide on the "
          "planned number of seeds, not on a partial one.\n\n";
}

/// The table of every variant's metrics.
void metrics_table_markdown(std::ostringstream& md, const Plan& plan, const Metrics& m) {
  const auto& variants = plan.variants;
  md << "| metric |";
  for (const auto& v : variants) md << " " << v.name << " |";
  md << "\n| --- |";
  for (std::size_t v = 0; v < variants.size(); ++v) md << " --- |";
  md << "\n";
  for (const auto& k : m.tested) {
    md << "| " << k << " |";
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const auto& values = m.values[v].at(k);
      const auto s = stats::summarize(values);
      if (s.n == 0)
        md << " — |";  // the variant has no such metric (another node type)
      else if (is_rate(k, values))
        md << " " << value_cell(k, values) << " |";
      else
        md << " " << fmt(s.mean) << " ± " << fmt(s.std, 2) << " [" << fmt(s.ci_low) << ", "
           << fmt(s.ci_high) << "] |";
    }
    md << "\n";
  }
  md << "\nCells: mean ± sample std [95% t confidence interval of the mean]; for 0/1 task "
        "metrics, successes/runs [95% Wilson interval]";
  if (!m.binary_task.empty()) md << ", a failed run counting as a failure";
  md << ".";
  if (m.tested.size() < m.order.size())
    md << " The metrics of `--metrics`; compare.json has all " << m.order.size() << ".";
  md << "\n";
}

/// One row of a results table: metric `r` of variant `v` against the baseline.
void test_row_markdown(std::ostringstream& md, const Metrics& m, std::size_t v,
                       const MetricTest& r) {
  md << "| " << r.key << " | " << value_cell(r.key, m.values[0].at(r.key)) << " | "
     << value_cell(r.key, m.values[v].at(r.key)) << " | " << signed_fmt(r.diff.mean);
  if (r.n >= 2) md << " [" << fmt(r.boot.low) << ", " << fmt(r.boot.high) << "]";
  md << " | ";
  switch (r.kind) {
    case MetricTest::Kind::kNone:
      md << r.why_not << " | — | — | — | n/a |\n";
      return;
    case MetricTest::Kind::kPairedT:
      md << "paired t, t(" << r.t.dof << ") = " << fmt(r.t.t, 3);
      break;
    case MetricTest::Kind::kMcNemar:
      md << "exact McNemar, " << r.mc.b << " vs " << r.mc.c << " discordant";
      break;
  }
  md << " | " << fmt(r.p, 3) << " | " << fmt(r.p_holm, 3) << (r.p_holm < kAlpha ? " *" : "")
     << " | ";
  if (r.kind == MetricTest::Kind::kPairedT)
    md << fmt(r.w.p_value, 3) << " (" << (r.w.exact ? "exact" : "normal approx.") << ")";
  else
    md << "—";
  md << " | " << (std::isfinite(r.seeds80) ? fmt(r.seeds80, 6) : "n/a") << " |\n";
}

/// The results table of variant `v` against the baseline (variant 0).
void results_markdown(std::ostringstream& md, const Plan& plan, const Metrics& m, std::size_t v,
                      const std::vector<MetricTest>& tests) {
  const auto& a = plan.variants[0].name;
  const auto& b = plan.variants[v].name;
  md << "\n## " << b << " − " << a << " (paired by seed)\n\n"
     << "| metric | " << a << " | " << b << " | " << b << " − " << a
     << " [95% bootstrap CI] | test | p | Holm p | Wilcoxon p | seeds for 80% power |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : tests) test_row_markdown(md, m, v, r);
  md << "\nDifferences are " << b << " minus " << a
     << " on the same seed, mean over the seeds [95% percentile bootstrap interval, "
     << stats::kBootstrapResamples << " resamples, seed " << stats::kBootstrapSeed
     << "]. Test: exact McNemar for 0/1 metrics (discordant seeds: " << a << " only vs " << b
     << " only), the paired t-test otherwise, with the Wilcoxon signed-rank test alongside "
        "(no normality assumed). p is two-sided; Holm p is adjusted across the tested metrics "
        "of this table; `*`: Holm p < 0.05. Seeds for 80% power: the paired seeds a new "
        "comparison needs to detect this difference at two-sided α = 0.05 "
        "(docs/controllers.md, Statistics).\n";
}

/// The failed runs, each with how it ended and the last lines of its output.
void failed_runs_markdown(std::ostringstream& md, const Plan& plan, const Metrics& m) {
  md << "\n## Failed runs\n\n"
     << "Run them again with `amflow compare " << plan.dir.string() << " --rerun-failed`.\n\n";
  if (!m.binary_task.empty()) {
    md << "Counted as failures (0) in";
    for (const auto& k : m.binary_task) md << " `" << k << "`";
    md << "; missing in the other metrics.\n\n";
  }
  for (std::size_t i : m.failed) {
    const auto& j = plan.jobs[i];
    md << "- `" << plan.variants[j.variant].name << "` seed " << j.seed << ": ";
    if (!j.lost.empty())
      md << j.lost;
    else if (j.timed_out)
      md << "timed out, exit status " << j.status;
    else
      md << "exit status " << j.status;
    md << (m.wrote[i] ? "" : ", no metrics.json") << " (`"
       << fs::relative(output_file(j), plan.dir).string() << "`)";
    const auto tail = output_tail(output_file(j));
    if (tail.empty()) {
      md << ", no output\n";
    } else {
      md << ", last lines:\n\n  ```\n";
      for (const auto& l : tail) md << "  " << l << "\n";
      md << "  ```\n";
    }
  }
}

/// compare.md: the table of every variant's metrics, one results table per
/// variant against the baseline, and the failed runs.
std::string comparison_markdown(const Plan& plan, const Metrics& m,
                                const std::vector<std::vector<MetricTest>>& tests) {
  std::ostringstream md;
  header_markdown(md, plan, m);
  metrics_table_markdown(md, plan, m);
  for (std::size_t v = 1; v < plan.variants.size(); ++v)
    results_markdown(md, plan, m, v, tests[v - 1]);
  provenance_markdown(md, plan);
  if (!m.failed.empty()) failed_runs_markdown(md, plan, m);
  return md.str();
}

}  // namespace

std::size_t write_summary(const Plan& plan) {
  const Metrics metrics = collect_metrics(plan);
  std::vector<std::vector<MetricTest>> tests;
  for (std::size_t v = 1; v < plan.variants.size(); ++v) tests.push_back(test_pair(metrics, v));
  // Written beside and renamed: a summary is complete or the previous one.
  const auto put = [&](const char* name, const std::string& text) {
    const fs::path tmp = plan.dir / (std::string(".") + name + ".tmp");
    std::ofstream(tmp) << text;
    fs::rename(tmp, plan.dir / name);
  };
  put("compare.json", comparison_json(plan, metrics, tests).dump(2) + "\n");
  put("compare.md", comparison_markdown(plan, metrics, tests));
  return metrics.failed.size();
}

}  // namespace amflow::cmp
