// `amflow collect`: a recording pipeline on successive seeds (each run a
// RunSession without a run folder) until N demonstrations were kept.
#include <chrono>
#include <cstdio>

#include "amflow/framework/run_session.hpp"
#include "cli.hpp"

namespace amflow::cli {

namespace {

// Runs the pipeline on successive seeds until `demos` runs have saved a
// demonstration. The convention (docs/plugins.md, "Recording for amflow
// collect"): a recording node sets the metric collect.saved to 1 (kept) or 0
// (discarded); optionally collect.samples (shown) and collect.failed (set
// when it could not write: the collection stops).
constexpr const char* kCollectSaved = "collect.saved";
constexpr const char* kCollectSamples = "collect.samples";
constexpr const char* kCollectFailed = "collect.failed";

int cmd_collect(const Common& c, int demos, int max_runs, bool verbose) {
  std::uint64_t seed = 0;
  {
    auto first = load_pipeline(c.pipeline, c.options());
    seed = first.clock.seed;
  }
  if (max_runs <= 0) max_runs = 2 * demos + 10;
  int saved = 0, runs = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  while (saved < demos && runs < max_runs) {
    RunRequest req;
    req.pipeline = c.pipeline;
    req.load = c.options();
    req.load.seed = seed + static_cast<std::uint64_t>(runs);
    req.write_folder = false;  // the recording node writes what matters
    req.terminal_level = verbose ? LogLevel::kInfo : LogLevel::kWarn;
    req.interrupted = [] { return g_interrupted.load(); };
    const auto run_seed = static_cast<unsigned long long>(*req.load.seed);
    RunSession session(std::move(req));
    catch_stop_signals();
    const RunOutcome& out = session.run();
    const RunResult& r = out.result;
    ++runs;
    if (r.status == RunStatus::kInterrupted) {
      // The episode was cut short: its recording node discards it (it saves
      // only what the run finished), and what was saved before stays.
      std::fprintf(stderr,
                   "interrupted at seed %llu: %d demonstrations saved before it; run again with "
                   "--seed %llu to go on\n",
                   run_seed, saved, run_seed);
      return out.exit_status(stop_signal());
    }
    if (r.status != RunStatus::kCompleted) {
      std::fprintf(stderr, "error: seed %llu: run %s: %s\n", run_seed, to_string(r.status),
                   r.message.c_str());
      return kExitRunFailed;
    }
    const auto it = r.metrics.find(kCollectSaved);
    if (it == r.metrics.end()) {
      std::fprintf(stderr,
                   "error: pipeline '%s' records nothing to collect: no node sets the metric "
                   "%s (add a recording node, e.g. a recorder plugin's; see docs/plugins.md)\n",
                   c.pipeline.c_str(), kCollectSaved);
      return kExitInvalid;
    }
    if (const auto f = r.metrics.find(kCollectFailed); f != r.metrics.end() && f->second != 0) {
      std::fprintf(stderr,
                   "error: seed %llu: the recording could not be written (see the log line "
                   "above)\n",
                   run_seed);
      return kExitRunFailed;
    }
    const bool ok = it->second > 0.5;
    saved += ok ? 1 : 0;
    const auto samples = r.metrics.find(kCollectSamples);
    std::printf("seed %5llu: %s (%g samples, %.2f s wall)   demos %d/%d\n", run_seed,
                ok ? "saved    " : "discarded", samples == r.metrics.end() ? 0.0 : samples->second,
                r.wall_seconds, saved, demos);
    std::fflush(stdout);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("collected %d demonstrations in %d runs (seeds %llu..%llu), %.1f s\n", saved, runs,
              static_cast<unsigned long long>(seed),
              static_cast<unsigned long long>(seed + static_cast<std::uint64_t>(runs) - 1), wall);
  return saved >= demos ? kExitOk : kExitRunFailed;
}

}  // namespace

Command add_collect(CLI::App& app) {
  struct Args {
    Common c;
    int demos = 0, max_runs = 0;
    bool verbose = false;
  };
  auto a = std::make_shared<Args>();
  auto* collect = app.add_subcommand(
      "collect",
      "Record demonstrations: run a recording pipeline on successive seeds until N runs "
      "were kept (a node sets the metric collect.saved; docs/plugins.md)");
  a->c.add(collect);
  collect->add_option("--demos", a->demos, "Demonstrations to save")
      ->required()
      ->check(kCountValidator);
  collect->add_option("--max-runs", a->max_runs, "Give up after this many runs (default 2N + 10)");
  collect->add_flag("-v,--verbose", a->verbose, "Show nodes' info log lines");
  return {collect, [a] { return cmd_collect(a->c, a->demos, a->max_runs, a->verbose); }};
}

}  // namespace amflow::cli
