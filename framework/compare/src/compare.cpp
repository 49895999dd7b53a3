// `amflow compare`, planning: which variants on which seeds, in which
// folder; plan.json, and resuming or growing a comparison from it.
#include "amflow/framework/compare.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/framework/yaml_tree.hpp"
#include "amflow/version.hpp"
#include "compare_internal.hpp"

namespace amflow {

using cmp::cli_loc;
namespace fs = std::filesystem;

namespace cmp {

Loc cli_loc(const std::string& what) {
  return Loc{std::make_shared<const std::string>(what), 0, 0};
}

}  // namespace cmp

namespace {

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

std::string stamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::ostringstream os;
  os << std::put_time(&tm, "%Y%m%d-%H%M%S");
  return os.str();
}

/// A variant name is a folder name: letters, digits and ._=+- only.
std::string folder_safe(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '=' &&
        c != '+' && c != '-')
      c = '_';
  return s;
}

/// 64-bit FNV-1a as 16 hex digits: identifies a resolved pipeline's text.
std::string text_digest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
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
  if (folder_safe(v.name) != v.name)
    throw ConfigurationError(
        cli_loc("--variant " + spec), "",
        "variant name '" + v.name + "' names a folder: use letters, digits and . _ = + - only");
  for (const auto& kv : split_top_level(spec.substr(colon + 1), ',')) {
    if (kv.find('=') == std::string::npos || kv.front() == '=')
      throw ConfigurationError(cli_loc("--variant " + spec), "",
                               "override '" + kv + "' is not KEY=VALUE");
    v.sets.push_back(kv);
  }
  return v;
}

std::vector<CompareVariant> grid_variants(const std::vector<std::string>& specs) {
  struct Axis {
    std::string key;
    std::vector<std::string> parts;  // the key's dotted components
    std::vector<std::string> values;
    std::string label;
  };
  std::vector<Axis> axes;
  for (const auto& spec : specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw ConfigurationError(
          cli_loc("--grid " + spec), "",
          "expected KEY=V1,V2,..., e.g. nodes.controller.params.horizon=10,20");
    Axis a;
    a.key = spec.substr(0, eq);
    a.values = split_top_level(spec.substr(eq + 1), ',');
    for (const auto& v : a.values)
      if (v.empty())
        throw ConfigurationError(cli_loc("--grid " + spec), "", "an empty value in the list");
    std::set<std::string> seen;
    for (const auto& v : a.values)
      if (!seen.insert(v).second)
        throw ConfigurationError(cli_loc("--grid " + spec), "", "value '" + v + "' given twice");
    for (const auto& ax : axes)
      if (ax.key == a.key)
        throw ConfigurationError(cli_loc("--grid " + spec), "",
                                 "key '" + a.key + "' is already a grid axis");
    std::stringstream ss(a.key);
    for (std::string part; std::getline(ss, part, '.');) a.parts.push_back(part);
    axes.push_back(std::move(a));
  }
  // Each axis is labelled by the shortest suffix of its key no other axis shares.
  for (auto& a : axes) {
    for (std::size_t n = 1; n <= a.parts.size(); ++n) {
      std::string label;
      for (std::size_t i = a.parts.size() - n; i < a.parts.size(); ++i)
        label += (label.empty() ? "" : ".") + a.parts[i];
      bool unique = true;
      for (const auto& b : axes) {
        if (&b == &a || b.parts.size() < n) continue;
        std::string other;
        for (std::size_t i = b.parts.size() - n; i < b.parts.size(); ++i)
          other += (other.empty() ? "" : ".") + b.parts[i];
        unique = unique && other != label;
      }
      a.label = label;
      if (unique) break;
    }
  }
  std::vector<CompareVariant> out(1);
  for (const auto& a : axes) {
    std::vector<CompareVariant> next;
    for (const auto& v : out)
      for (const auto& value : a.values) {
        CompareVariant w = v;
        w.name += (w.name.empty() ? "" : "+") + folder_safe(a.label + "=" + value);
        w.sets.push_back(a.key + "=" + value);
        next.push_back(std::move(w));
      }
    out = std::move(next);
  }
  return axes.empty() ? std::vector<CompareVariant>{} : out;
}

namespace cmp {

std::vector<std::string> run_argv(const fs::path& exe, const Plan& plan, const Job& j) {
  const auto& v = plan.variants[j.variant];
  std::vector<std::string> args = {exe.string(), "run",         plan.pipeline,
                                   "--quiet",    "--seed",      std::to_string(j.seed),
                                   "--run-dir",  j.dir.string()};
  if (!v.pipeline_variant.empty()) args.insert(args.end(), {"--variant", v.pipeline_variant});
  for (const auto& s : plan.sets) args.insert(args.end(), {"--set", s});
  for (const auto& s : v.sets) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), plan.run_flags.begin(), plan.run_flags.end());
  return args;
}

}  // namespace cmp

namespace {

using cmp::Job;
using cmp::Plan;

/// The amflow build that makes the runs: a comparison is finished by the
/// build that started it.
nlohmann::ordered_json current_build() {
  const BuildInfo& i = build_info();
  nlohmann::ordered_json b;
  b["version"] = i.version;
  b["commit"] = i.commit;
  b["dirty"] = i.dirty ? nlohmann::json(*i.dirty) : nlohmann::json();
  b["compiler"] = i.compiler;
  b["build_type"] = i.build_type;
  b["sdk_abi"] = AMFLOW_SDK_ABI_VERSION;
  return b;
}

std::string build_text(const nlohmann::ordered_json& b) {
  // A plan.json from elsewhere may hold anything: no typed value() here.
  std::string s = "amflow " + (b.contains("version") && b["version"].is_string()
                                   ? b["version"].get<std::string>()
                                   : std::string("?"));
  if (b.contains("commit") && b["commit"].is_string())
    s += " (commit " + b["commit"].get<std::string>().substr(0, 12) +
         (b.contains("dirty") && b["dirty"] == true ? ", dirty" : "") + ")";
  return s;
}

/// The variants to compare: the pipeline's (all, or those of --variants),
/// crossed with the grid, then the ad-hoc ones. @throws ConfigurationError
/// for an unknown or repeated name, or fewer than two.
std::vector<CompareVariant> select_variants(const CompareOptions& opts,
                                            const PipelineConfig& base) {
  std::vector<std::string> known;
  for (const auto& v : base.variants) known.push_back(v.name);
  for (const auto& n : opts.only)
    if (std::find(known.begin(), known.end(), n) == known.end())
      throw ConfigurationError(cli_loc("--variants"), "",
                               "unknown variant '" + n + "'" + did_you_mean(n, known) +
                                   "; defined: " + (known.empty() ? "(none)" : join(known)));
  std::vector<CompareVariant> variants;
  std::vector<std::string> bases = opts.only;
  const auto grid = grid_variants(opts.grid);
  if (bases.empty() && opts.adhoc.empty() && grid.empty()) bases = known;
  if (!grid.empty()) {
    if (bases.empty()) bases.push_back("");
    for (const auto& b : bases)
      for (const auto& g : grid)
        variants.push_back({b.empty() ? g.name : b + "+" + g.name, b, g.sets});
  } else {
    for (const auto& b : bases) variants.push_back({b, b, {}});
  }
  for (const auto& spec : opts.adhoc) variants.push_back(parse_adhoc_variant(spec));
  if (variants.size() < 2)
    throw ConfigurationError(cli_loc(opts.pipeline.string()), "variants",
                             "a comparison needs at least two variants; the pipeline defines " +
                                 std::to_string(known.size()) +
                                 (known.empty() ? "" : " (" + join(known) + ")") +
                                 "; add some with --variant NAME:KEY=VALUE,... or --grid "
                                 "KEY=V1,V2,...");
  std::set<std::string> names;
  for (const auto& v : variants)
    if (!names.insert(v.name).second)
      throw ConfigurationError(cli_loc("--variant"), "", "variant '" + v.name + "' given twice");
  return variants;
}

/// Each variant's pipeline must load and resolve (every variant's errors
/// are reported together); returns the digest of each resolved pipeline.
/// @throws ConfigurationError
std::vector<std::string> resolve_variants(const std::string& pipeline,
                                          const std::vector<std::string>& sets,
                                          const std::vector<CompareVariant>& variants,
                                          std::uint64_t seed0, const CompareOptions& opts) {
  std::vector<Diagnostic> diags;
  std::vector<std::string> digests;
  for (const auto& v : variants) {
    LoadOptions lo{sets, v.pipeline_variant, seed0};
    for (const auto& s : v.sets) lo.sets.push_back(s);
    try {
      const auto p = prepare_pipeline(pipeline, lo);
      digests.push_back(text_digest(to_yaml(resolved_document(p->graph))));
    } catch (const ConfigurationError& e) {
      for (auto d : e.diagnostics()) {
        // A grid value's override is named as the grid gave it.
        for (const auto& g : opts.grid) {
          const auto key = g.substr(0, g.find('='));
          if (d.loc.file && d.loc.file->rfind("--set " + key + "=", 0) == 0)
            d.loc.file = std::make_shared<const std::string>("--grid " + g);
        }
        d.message = "variant '" + v.name + "': " + d.message;
        diags.push_back(std::move(d));
      }
      digests.push_back("");
    }
  }
  if (!diags.empty()) throw ConfigurationError(sorted_diagnostics(std::move(diags)));
  return digests;
}

void list_jobs(Plan& p) {
  p.jobs.clear();
  for (std::size_t s = 0; s < p.nseeds; ++s)
    for (std::size_t v = 0; v < p.variants.size(); ++v) {
      Job j;
      j.variant = v;
      j.seed = p.seed0 + s;
      j.dir = p.dir / p.variants[v].name / ("seed" + std::to_string(j.seed));
      p.jobs.push_back(j);
    }
}

nlohmann::ordered_json plan_json(const Plan& p) {
  nlohmann::ordered_json j;
  j["format"] = "amflow comparison";
  j["format_version"] = 1;
  j["amflow"] = p.build;
  j["pipeline"] = p.pipeline;
  j["name"] = p.name;
  j["sets"] = p.sets;
  j["variants"] = nlohmann::json::array();
  for (std::size_t v = 0; v < p.variants.size(); ++v)
    j["variants"].push_back({{"name", p.variants[v].name},
                             {"pipeline_variant", p.variants[v].pipeline_variant},
                             {"sets", p.variants[v].sets},
                             {"resolved", p.digests[v]}});
  j["first_seed"] = p.seed0;
  j["seeds"] = p.nseeds;
  return j;
}

void write_plan(const Plan& p) {
  const fs::path tmp = p.dir / ".plan.json.tmp";
  std::ofstream(tmp) << plan_json(p).dump(2) << "\n";
  fs::rename(tmp, cmp::plan_file(p.dir));
}

}  // namespace

namespace cmp {

// Outside the anonymous namespace so that the fuzz target (fuzz/) reaches it.
Plan read_plan(const fs::path& dir) {
  const fs::path file = cmp::plan_file(dir);
  const Loc at = cli_loc(file.string());
  nlohmann::json j;
  try {
    std::ifstream f(file);
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigurationError(at, "", std::string("not a comparison's plan: ") + e.what());
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != "amflow comparison")
    throw ConfigurationError(at, "format",
                             "not a comparison's plan (no format: amflow comparison)");
  // value() throws a type_error for a key of another type: compare the JSON.
  const nlohmann::json version =
      j.contains("format_version") ? j["format_version"] : nlohmann::json();
  if (version != nlohmann::json(1))
    throw ConfigurationError(at, "format_version",
                             "format version " + version.dump() + "; this amflow reads version 1");
  Plan p;
  p.dir = dir;
  try {
    p.build = j.at("amflow");
    p.pipeline = j.at("pipeline").get<std::string>();
    p.name = j.at("name").get<std::string>();
    p.sets = j.at("sets").get<std::vector<std::string>>();
    for (const auto& v : j.at("variants")) {
      p.variants.push_back({v.at("name").get<std::string>(),
                            v.at("pipeline_variant").get<std::string>(),
                            v.at("sets").get<std::vector<std::string>>()});
      p.digests.push_back(v.at("resolved").get<std::string>());
    }
    p.seed0 = j.at("first_seed").get<std::uint64_t>();
    p.nseeds = j.at("seeds").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigurationError(at, "", std::string("incomplete comparison plan: ") + e.what());
  }
  // What the plan says becomes folder names and a job list: a plan edited
  // by hand or from elsewhere must not name folders outside the comparison
  // (a variant "..": its runs' folders are removed before they run) nor ask
  // for billions of jobs (fuzz/targets/fuzz_compare_files.cpp checks both).
  std::vector<Diagnostic> bad;
  std::set<std::string> names;
  for (std::size_t v = 0; v < p.variants.size(); ++v) {
    const std::string& n = p.variants[v].name;
    if (n.empty() || n == "." || n == ".." || folder_safe(n) != n)
      bad.push_back({at, "variants." + std::to_string(v) + ".name",
                     "'" + n + "' is not a folder name (letters, digits and ._=+- only)"});
    else if (!names.insert(n).second)
      bad.push_back(
          {at, "variants." + std::to_string(v) + ".name", "variant '" + n + "' appears twice"});
  }
  if (p.variants.empty()) bad.push_back({at, "variants", "no variants"});
  constexpr std::size_t kMaxSeeds = 1000000;
  if (p.nseeds < 1 || p.nseeds > kMaxSeeds)
    bad.push_back(
        {at, "seeds",
         std::to_string(p.nseeds) + " seeds; expected 1 to " + std::to_string(kMaxSeeds)});
  else if (p.seed0 > std::numeric_limits<std::uint64_t>::max() - p.nseeds)
    bad.push_back({at, "first_seed", "first_seed + seeds overflows 64 bits"});
  if (!bad.empty()) throw ConfigurationError(std::move(bad));
  return p;
}

}  // namespace cmp

namespace {

bool same_variants(const std::vector<CompareVariant>& a, const std::vector<CompareVariant>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].name != b[i].name || a[i].pipeline_variant != b[i].pipeline_variant ||
        a[i].sets != b[i].sets)
      return false;
  return true;
}

std::string variant_names(const std::vector<CompareVariant>& v) {
  std::vector<std::string> n;
  for (const auto& x : v) n.push_back(x.name);
  return join(n);
}

bool asks_for_variants(const CompareOptions& o) {
  return !o.only.empty() || !o.adhoc.empty() || !o.grid.empty();
}

/// A new comparison: everything validated before the folder is made.
Plan plan_new(const CompareOptions& opts) {
  Plan p;
  const PipelineConfig base =
      load_pipeline(opts.pipeline, LoadOptions{opts.sets, "", std::nullopt});
  // Absolute: the folder is resumed from anywhere (and on Slurm's nodes).
  p.pipeline = fs::weakly_canonical(fs::absolute(opts.pipeline)).string();
  p.name = base.name;
  p.sets = opts.sets;
  p.variants = select_variants(opts, base);
  const int seeds = opts.seeds.value_or(10);
  if (seeds < 1) throw ConfigurationError(cli_loc("--seeds"), "", "need at least one seed");
  p.seed0 = opts.first_seed.value_or(base.clock.seed);
  p.nseeds = static_cast<std::size_t>(seeds);
  p.digests = resolve_variants(p.pipeline, p.sets, p.variants, p.seed0, opts);
  p.build = current_build();
  if (!opts.dir.empty()) {
    p.dir = opts.dir;
  } else {
    p.dir = opts.out_root / p.name / ("compare-" + stamp_now());
    for (int i = 2; fs::exists(p.dir); ++i)
      p.dir = opts.out_root / p.name / ("compare-" + stamp_now() + "-" + std::to_string(i));
  }
  if (fs::exists(p.dir) && !fs::is_empty(p.dir))
    throw ConfigurationError(cli_loc(p.dir.string()), "",
                             "the folder exists, is not empty and holds no plan.json: not a "
                             "comparison of amflow's; name an empty or new folder");
  return p;
}

/// An existing comparison: its plan, checked against this build, the
/// pipeline as it resolves now, and what the command line asks for.
Plan plan_resume(const CompareOptions& opts, const fs::path& dir, bool pipeline_given) {
  Plan p = cmp::read_plan(dir);
  const std::string where = cmp::plan_file(dir).string();
  const auto now = current_build();
  auto started_by = p.build;
  started_by.erase("later_builds");
  const bool same_build = nlohmann::json(now) == nlohmann::json(started_by);
  if (opts.summary_only) return p;  // runs nothing: nothing to check against this build
  if (!same_build && !opts.allow_other_build)
    throw ConfigurationError(
        cli_loc(where), "amflow",
        "the comparison was started by " + build_text(started_by) + "; this is " + build_text(now) +
            ": runs of two builds are not merged. Start a new folder, or pass "
            "--allow-other-build to add this build's runs (each run's provenance is kept)");
  if (pipeline_given) {
    if (fs::weakly_canonical(opts.pipeline) != fs::weakly_canonical(p.pipeline))
      throw ConfigurationError(cli_loc(where), "pipeline",
                               "the folder compares " + p.pipeline + ", not " +
                                   opts.pipeline.string() + "; name another folder");
  } else if (asks_for_variants(opts) || !opts.sets.empty()) {
    throw ConfigurationError(cli_loc(dir.string()), "",
                             "the folder's plan.json fixes the variants and overrides; resume "
                             "without --variants, --variant, --grid or --set (or give the "
                             "pipeline and --dir to check them)");
  }
  if (pipeline_given) {
    const PipelineConfig base =
        load_pipeline(opts.pipeline, LoadOptions{opts.sets, "", std::nullopt});
    const auto asked = select_variants(opts, base);
    if (!same_variants(asked, p.variants) || opts.sets != p.sets)
      throw ConfigurationError(cli_loc(where), "variants",
                               "the folder compares " + variant_names(p.variants) +
                                   (p.sets.empty() ? "" : " with --set " + join(p.sets)) +
                                   "; this command asks for " + variant_names(asked) +
                                   (opts.sets.empty() ? "" : " with --set " + join(opts.sets)) +
                                   ": name another folder for another comparison");
  }
  if (opts.first_seed && *opts.first_seed != p.seed0)
    throw ConfigurationError(cli_loc("--seed"), "",
                             "the comparison starts at seed " + std::to_string(p.seed0) +
                                 "; its seeds can grow (--seeds), not move");
  if (opts.seeds) {
    if (*opts.seeds < static_cast<int>(p.nseeds))
      throw ConfigurationError(cli_loc("--seeds"), "",
                               "the comparison has " + std::to_string(p.nseeds) +
                                   " seeds; --seeds " + std::to_string(*opts.seeds) +
                                   " would drop runs (a comparison only grows)");
    p.nseeds = static_cast<std::size_t>(*opts.seeds);
  }
  const auto digests = resolve_variants(p.pipeline, p.sets, p.variants, p.seed0, opts);
  for (std::size_t v = 0; v < p.variants.size(); ++v)
    if (digests[v] != p.digests[v])
      throw ConfigurationError(
          cli_loc(where), "variants",
          "variant '" + p.variants[v].name + "' of " + p.pipeline +
              " resolves differently from when the comparison started (the pipeline, a file it "
              "includes, or a plugin's parameters changed): its new runs would not be the same "
              "experiment; start a new folder");
  if (!same_build) {  // --allow-other-build: the plan lists every build that added runs
    auto& others = p.build["later_builds"];
    bool listed = false;
    for (const auto& b : others) listed = listed || nlohmann::json(b) == nlohmann::json(now);
    if (!listed) others.push_back(now);
  }
  return p;
}

/// Holds the folder's lock for the comparison's lifetime.
class FolderLock {
 public:
  explicit FolderLock(const fs::path& dir) {
    fd_ = ::open((dir / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0 || flock(fd_, LOCK_EX | LOCK_NB) != 0)
      throw ConfigurationError(cli_loc(dir.string()), "",
                               "another amflow compare is running on this folder");
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

extern "C" void on_stop_signal(int) { cmp::g_interrupted = true; }

/// SIGINT, SIGTERM and SIGHUP set g_interrupted while it lives (no
/// SA_RESTART: waits return early).
class StopSignals {
 public:
  StopSignals() {
    cmp::g_interrupted = false;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old_[i]);
  }
  ~StopSignals() {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old_[i], nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  struct sigaction old_[3];
};

/// --summary-only: compare.json and compare.md of the seeds whose runs
/// have all ended, from the first seed on; no lock (the comparison may be
/// running), nothing run, plan.json untouched.
int summarize_partial(const CompareOptions& opts, const fs::path& dir, fs::path* folder) {
  Plan plan = plan_resume(opts, dir, false);
  if (folder) *folder = plan.dir;
  list_jobs(plan);
  plan.focus = opts.metrics;
  const std::size_t nv = plan.variants.size();
  std::size_t complete = 0;
  while (complete < plan.nseeds) {
    bool all = true;
    for (std::size_t v = 0; v < nv; ++v)
      all = all && cmp::read_status(plan.jobs[complete * nv + v]);
    if (!all) break;
    ++complete;
  }
  if (complete == 0)
    throw ConfigurationError(cli_loc(dir.string()), "",
                             "no seed has all its runs ended yet: nothing to summarise");
  plan.planned_seeds = plan.nseeds;
  plan.nseeds = complete;
  plan.jobs.resize(complete * nv);
  return cmp::write_summary(plan) == 0 ? 0 : 1;
}

/// What is left of a plan: runs without a status, and failures if
/// `rerun_failed` (both reset: what an interrupted run left is removed).
/// `kept_failures` counts the failed runs kept.
std::vector<std::size_t> jobs_to_run(Plan& plan, bool rerun_failed, std::size_t& kept_failures) {
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < plan.jobs.size(); ++i) {
    Job& j = plan.jobs[i];
    const bool ended = cmp::read_status(j);
    const bool failed = ended && (j.status != 0 || !fs::exists(j.dir / "metrics.json"));
    if (!ended || (failed && rerun_failed)) {
      std::error_code ec;
      fs::remove_all(j.dir, ec);  // what an interrupted run left
      Job fresh;
      fresh.variant = j.variant;
      fresh.seed = j.seed;
      fresh.dir = j.dir;
      j = fresh;
      todo.push_back(i);
    } else if (failed) {
      ++kept_failures;
    }
  }
  return todo;
}

}  // namespace

int run_compare(const CompareOptions& opts, fs::path* folder) {
  // Resume when pointed at a comparison folder (or --dir holds one).
  fs::path existing;
  if (fs::is_directory(opts.pipeline))
    existing = opts.pipeline;
  else if (!opts.dir.empty() && fs::exists(cmp::plan_file(opts.dir)))
    existing = opts.dir;
  if (!existing.empty() && !fs::exists(cmp::plan_file(existing)))
    throw ConfigurationError(cli_loc(existing.string()), "",
                             "not a comparison folder (no plan.json); give a pipeline file to "
                             "start one");
  const bool resume = !existing.empty();
  if (opts.summary_only) {
    if (!resume)
      throw ConfigurationError(cli_loc(opts.pipeline.string()), "",
                               "--summary-only needs a comparison folder (with plan.json)");
    return summarize_partial(opts, existing, folder);
  }
  if (resume && !opts.dir.empty() && fs::is_directory(opts.pipeline))
    throw ConfigurationError(cli_loc("--dir"), "",
                             "give either a comparison folder or --dir, not both");
  Plan plan = resume ? plan_resume(opts, existing, !fs::is_directory(opts.pipeline))
                     : plan_new(opts);  // everything validated before the first run
  fs::create_directories(plan.dir);
  FolderLock lock(plan.dir);
  if (folder) *folder = plan.dir;
  write_plan(plan);
  list_jobs(plan);
  plan.focus = opts.metrics;
  plan.run_flags = opts.run_flags;

  std::size_t kept_failures = 0;
  const std::vector<std::size_t> todo = jobs_to_run(plan, opts.rerun_failed, kept_failures);
  if (opts.progress && resume)
    std::fprintf(stderr, "%s: %zu of %zu runs done, %zu to run%s\n", plan.dir.c_str(),
                 plan.jobs.size() - todo.size(), plan.jobs.size(), todo.size(),
                 kept_failures ? (" (" + std::to_string(kept_failures) +
                                  " failed runs kept; --rerun-failed runs them again)")
                                     .c_str()
                               : "");
  bool finished = true;
  if (!todo.empty()) {
    StopSignals signals;
    finished = opts.exec.kind == ExecutorOptions::Kind::kSlurm
                   ? cmp::execute_slurm(opts, plan, todo)
                   : cmp::execute_local(opts, plan, todo);
  }
  if (!finished) {
    std::size_t done = 0;
    for (auto& j : plan.jobs) done += cmp::read_status(j);
    std::fprintf(stderr,
                 "interrupted: %zu of %zu runs finished and kept; continue with\n"
                 "  amflow compare %s\n",
                 done, plan.jobs.size(), plan.dir.c_str());
    return 130;
  }
  for (auto& j : plan.jobs)
    if (!cmp::read_status(j)) {
      j.status = -1;
      j.lost = "no status.json: the run never reported";
    }
  return cmp::write_summary(plan) == 0 ? 0 : 1;
}

}  // namespace amflow
