// `amflow run PIPELINE`: one run through RunSession, with a progress line on
// a terminal, the summary, and optionally plots, the video and plugins' sinks.
#include <unistd.h>

#include <chrono>
#include <cstdio>

#include "amflow/framework/run_session.hpp"
#include "cli.hpp"

namespace amflow::cli {

namespace {

struct RunArgs {
  Common c;
  std::string out_root = "runs", run_dir;
  bool quiet = false, verbose = false, plots = false, video = false, record_at_end = false;
};

// The progress line: sim time, a bar, the speed; at most 10 redraws a second.
std::function<void(Time, Time)> progress_line() {
  const auto wall0 = std::chrono::steady_clock::now();
  return [wall0, last = std::chrono::steady_clock::time_point{}](Time now, Time end) mutable {
    const auto w = std::chrono::steady_clock::now();
    if (now < end && w - last < std::chrono::milliseconds(100)) return;
    last = w;
    const double frac =
        end.ns > 0 ? static_cast<double>(now.ns) / static_cast<double>(end.ns) : 1.0;
    const double wall = std::chrono::duration<double>(w - wall0).count();
    const int width = 30, fill = static_cast<int>(frac * width + 0.5);
    std::fprintf(stderr, "\r  sim %7.2f / %.2f s [%s%s] %3.0f%%  %6.1fx real time ", now.seconds(),
                 end.seconds(), std::string(static_cast<std::size_t>(fill), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - fill), '.').c_str(), frac * 100.0,
                 wall > 0 ? now.seconds() / wall : 0.0);
    std::fflush(stderr);
  };
}

int run(const RunArgs& a, const std::vector<std::string>& extras) {
  RunRequest req;
  req.pipeline = a.c.pipeline;
  req.load = a.c.options();
  req.out_root = a.out_root;
  req.run_dir = a.run_dir;
  req.record_while_running = !a.record_at_end;
  req.terminal_level = a.verbose ? LogLevel::kInfo : LogLevel::kWarn;
  req.interrupted = [] { return g_interrupted.load(); };
  if (a.video) req.sinks.push_back({"video", {}});
  if (!extras.empty()) {
    try {
      for (auto& [name, opts] : parse_sink_args(extras).sinks) req.sinks.push_back({name, opts});
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "error: run: %s\n", e.what());
      return kExitInvalid;
    }
  }
  const bool tty = isatty(STDERR_FILENO) && !a.quiet;
  if (tty) req.progress = progress_line();
  RunSession session(std::move(req));
  if (a.verbose)
    for (const auto& n : session.notes()) std::fprintf(stderr, "%s\n", note_text(n).c_str());
  catch_stop_signals();
  const RunOutcome* out = nullptr;
  try {
    out = &session.run();
  } catch (const RunRefused& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return e.exit_status();
  }
  if (tty) std::fprintf(stderr, "\n");
  for (const auto& m : out->result.metric_conflicts)
    std::fprintf(stderr, "warning: %s (first one kept)\n", m.c_str());
  for (const SinkOutcome& s : out->sinks) {
    if (s.failed) std::fprintf(stderr, "error: %s\n", s.error.c_str());
    for (const auto& w : s.report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  if (!a.quiet) std::fputs(summary_text(session, *out).c_str(), stdout);
  if (a.plots && draw_plots(out->folder) != kExitOk) return kExitRunFailed;
  return out->exit_status(stop_signal());
}

}  // namespace

Command add_run(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto extras = std::make_shared<std::vector<std::string>>();
  auto* run_app = app.add_subcommand("run", "Run a pipeline and write its run folder");
  a->c.add(run_app);
  run_app->add_option("--out", a->out_root, "Root folder of run folders")->capture_default_str();
  run_app->add_flag("-q,--quiet", a->quiet, "No progress and no summary");
  run_app->add_flag("-v,--verbose", a->verbose, "Show nodes' info log lines on the terminal");
  run_app->add_flag("--plots", a->plots,
                    "Draw plots/*.png into the run folder (needs python3-matplotlib)");
  run_app->add_flag("--video", a->video,
                    "Write video.mp4: the views the pipeline's 'video:' section names, with time, "
                    "phase and success");
  run_app->add_option("--run-dir", a->run_dir,
                      "Write the run into exactly this folder (instead of OUT/NAME/TIME-seedN)");
  run_app->add_flag("--record-at-end", a->record_at_end,
                    "Write run.db only when the run ends, not while it goes (a crash then loses "
                    "the recording)");
  run_app->allow_extras();
  run_app->footer([] { return sink_help(); });
  return {run_app, [a, run_app] { return run(*a, run_app->remaining()); }};
}

}  // namespace amflow::cli
