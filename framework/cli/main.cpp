// The `amflow` command: run, check, graph, plugins, compare, report, collect,
// and the commands plugins contribute (sdk: amflow/command.hpp), which
// `amflow <name>` finds in the plugin search path and runs.
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "amflow/framework/bag.hpp"
#include "amflow/framework/commands.hpp"
#include "amflow/framework/compare.hpp"
#include "amflow/framework/engine.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/pipeline.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "amflow/framework/provenance.hpp"
#include "amflow/framework/recorder.hpp"
#include "amflow/framework/run_dir.hpp"
#include "amflow/framework/tum_export.hpp"
#include "amflow/framework/video.hpp"
#include "amflow/version.hpp"

namespace fs = std::filesystem;
using namespace amflow;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitRunFailed = 1;
constexpr int kExitInvalid = 2;

std::atomic<bool> g_interrupted{false};
volatile std::sig_atomic_t g_signal = 0;  // the signal that asked to stop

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

void catch_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_run_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

/// The exit status of a run that ended with `status`.
int exit_status(RunStatus status) {
  if (status == RunStatus::kCompleted) return kExitOk;
  if (status == RunStatus::kInterrupted && g_signal != 0) return 128 + g_signal;
  return kExitRunFailed;
}

// Prints a diagnostic like a compiler does: the location, the message, and
// the offending source line with a caret under the column.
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

struct Common {
  std::string pipeline;
  std::vector<std::string> sets;
  std::string variant;
  std::optional<std::uint64_t> seed;
  void add(CLI::App* app) {
    app->add_option("pipeline", pipeline, "Pipeline YAML file")->required();
    app->add_option(
        "--set", sets,
        "Override a key: KEY.PATH=VALUE (repeatable), e.g. nodes.controller.params.horizon=30");
    app->add_option("--variant", variant, "Apply a variant from the pipeline's 'variants:'");
    app->add_option_function<std::uint64_t>(
           "--seed", [this](const std::uint64_t& v) { seed = v; },
           "Run seed (overrides clock.seed)")
        ->check(kSeedValidator);
  }
  LoadOptions options() const {
    LoadOptions o;
    o.sets = sets;
    o.variant = variant;
    o.seed = seed;
    return o;
  }
};

std::string note_text(const Diagnostic& n) {
  return n.loc.str() + ": note: " + n.key_path + ": " + n.message;
}

// Reads, loads and resolves; every phase's errors are reported together.
// The notes (what a type change dropped, plugins found on the search path)
// go to the terminal when `show_notes` (check, or run -v); run writes them
// to its log.txt in any case.
std::unique_ptr<PreparedPipeline> load(const Common& c, bool check_variants = false,
                                       bool show_notes = true) {
  PrepareOptions po;
  po.check_variants = check_variants;
  auto p = prepare_pipeline(c.pipeline, c.options(), po);
  if (show_notes)
    for (const auto& n : p->graph.notes) std::fprintf(stderr, "%s\n", note_text(n).c_str());
  return p;
}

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

int cmd_check(const Common& c) {
  auto l = load(c, /*check_variants=*/true);
  const auto& g = l->graph;
  // Constructing and configuring every node is part of checking: it catches
  // what only the node can know (a missing model file, an infeasible bound).
  { Engine engine(g, EngineOptions{}); }
  std::printf("ok: pipeline '%s' (%s): %zu nodes, %zu inputs connected, mode %s, %.3g s, seed %llu\n",
              l->cfg.name.c_str(), l->cfg.file.c_str(), g.nodes.size(), g.edges.size(),
              to_string(l->cfg.clock.mode), l->cfg.clock.duration,
              static_cast<unsigned long long>(l->cfg.clock.seed));
  std::printf("  plugins:");
  for (const auto& p : l->registry->plugins())
    std::printf(" %s %s", p->name.c_str(), p->version.c_str());
  std::printf("\n  execution order:");
  for (int i : g.order) std::printf(" %s", g.nodes[i].config->name.c_str());
  std::printf("\n");
  if (!l->cfg.variants.empty()) {
    std::printf("  variants:");
    for (const auto& v : l->cfg.variants) std::printf(" %s", v.name.c_str());
    std::printf("\n");
  }
  std::printf("  all %zu nodes constructed and configured\n", g.nodes.size());
  return kExitOk;
}

int cmd_graph(const Common& c, const std::string& out) {
  auto l = load(c);
  const std::string dot = to_dot(l->graph);
  if (out.empty() || out == "-") {
    std::fputs(dot.c_str(), stdout);
  } else {
    std::ofstream f(out);
    f << dot;
    std::fprintf(stderr, "wrote %s (render with: dot -Tpng %s -o graph.png)\n", out.c_str(),
                 out.c_str());
  }
  return kExitOk;
}

int draw_plots(const fs::path& dir);

// `amflow run --bag`: what to record (docs/ros.md, "Recording a run as a bag").
struct BagRequest {
  bool on = false;
  std::string compression = "lz4";
  std::vector<std::string> topics;  // NODE.OUTPUT; empty: bag_outputs()' default
};

// Starts the bag's writer before the run, so that a bag that cannot be
// written is an error before anything runs. Null and *rc set on an error.
std::unique_ptr<BagRecorder> start_bag(const BagRequest& bag, const ResolvedGraph& g,
                                       RunDirectory& dir, bool realtime, int* rc) {
  try {
    std::vector<std::string> skipped;
    std::vector<BagOutput> outs = bag_outputs(g, bag.topics, &skipped);
    if (outs.empty()) {
      std::fprintf(stderr,
                   "error: --bag: the pipeline has no output with a ROS type to record; name "
                   "some with --bag-topics NODE.OUTPUT,...\n");
      *rc = kExitInvalid;
      return nullptr;
    }
    const std::vector<BagStaticTransform> statics = bag_static_transforms(g);
    auto r = std::make_unique<BagRecorder>(std::move(outs), dir.path() / "run.bag", bag.compression,
                                           realtime, statics);
    std::string line = "bag: recording";
    for (const BagOutput& o : r->outputs()) line += " " + o.topic;
    dir.log_line(line);
    for (const BagStaticTransform& x : statics)
      dir.log_line("bag: /tf_static " + x.parent + " -> " + x.child + " from " + x.source);
    if (!skipped.empty()) {
      line = "bag: not recorded (no ROS type):";
      for (const std::string& k : skipped) line += " " + k;
      dir.log_line(line);
    }
    return r;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    *rc = kExitInvalid;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: --bag: %s\n", e.what());
    dir.log_line(std::string("error: --bag: ") + e.what());
    *rc = kExitRunFailed;
  }
  return nullptr;
}

int cmd_run(const Common& c, const std::string& out_root, const std::string& run_dir, bool quiet,
            bool verbose, bool plots, bool record_at_end, bool video = false,
            const BagRequest& bag = {}) {
  auto l = load(c, /*check_variants=*/false, /*show_notes=*/verbose);
  if (video && !l->graph.video.present) {
    std::fprintf(stderr,
                 "error: %s: --video: the pipeline has no 'video:' section saying what to film; "
                 "add one, e.g.\n  video: {views: [sim.camera], status: sim.task}\n(docs/"
                 "pipelines.md, \"Episode videos\")\n",
                 l->cfg.file.c_str());
    return kExitInvalid;
  }
  RunDirectory dir = run_dir.empty() ? RunDirectory(out_root, l->cfg) : RunDirectory::at(run_dir);
  std::unique_ptr<VideoRecorder> recorder_video;
  if (video) {
    if (const std::string why = VideoRecorder::check_encoder(dir.path()); !why.empty()) {
      std::fprintf(stderr, "error: --video: %s\n", why.c_str());
      return kExitRunFailed;
    }
    recorder_video = std::make_unique<VideoRecorder>(
        l->graph.video, dir.path() / "video.mp4",
        l->cfg.name + (l->cfg.variant.empty() ? "" : " variant " + l->cfg.variant) + ", seed " +
            std::to_string(l->cfg.clock.seed),
        l->cfg.clock.mode == ClockMode::kRealtime);
  }
  std::unique_ptr<BagRecorder> recorder_bag;
  if (bag.on) {
    int rc = kExitOk;
    recorder_bag = start_bag(bag, l->graph, dir, l->cfg.clock.mode == ClockMode::kRealtime, &rc);
    if (!recorder_bag) return rc;
  }
  Recorder recorder;
  const bool tty = isatty(STDERR_FILENO) && !quiet;
  EngineOptions eo;
  eo.recorder = &recorder;
  if (recorder_bag)
    for (std::size_t i = 0; i < recorder_bag->outputs().size(); ++i)
      eo.taps.emplace_back(recorder_bag->outputs()[i].output, &recorder_bag->input(i));
  if (recorder_video) {
    const ResolvedVideo& v = l->graph.video;
    for (std::size_t i = 0; i < v.views.size(); ++i)
      eo.taps.emplace_back(v.views[i], &recorder_video->view_input(i));
    if (v.has_status) eo.taps.emplace_back(v.status, &recorder_video->status_input());
  }
  eo.log.write = [&dir](const std::string& line) { dir.log_line(line); };
  eo.log.terminal_level = verbose ? LogLevel::kInfo : LogLevel::kWarn;
  eo.interrupted = [] { return g_interrupted.load(); };
  const auto wall0 = std::chrono::steady_clock::now();
  if (tty) {
    eo.progress = [wall0, last = std::chrono::steady_clock::time_point{}](Time now,
                                                                          Time end) mutable {
      // Redraw at most 10 times a second, and always at the end.
      const auto w = std::chrono::steady_clock::now();
      if (now < end && w - last < std::chrono::milliseconds(100)) return;
      last = w;
      const double frac =
          end.ns > 0 ? static_cast<double>(now.ns) / static_cast<double>(end.ns) : 1.0;
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      const int width = 30, fill = static_cast<int>(frac * width + 0.5);
      std::fprintf(stderr, "\r  sim %7.2f / %.2f s [%s%s] %3.0f%%  %6.1fx real time ",
                   now.seconds(), end.seconds(),
                   std::string(static_cast<std::size_t>(fill), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - fill), '.').c_str(), frac * 100.0,
                   wall > 0 ? now.seconds() / wall : 0.0);
      std::fflush(stderr);
    };
  }
  dir.write_pipeline(l->graph);
  // Provenance before anything runs, so that a run that faults (or a node
  // that throws while it is built) still says what produced it.
  Provenance prov = collect_provenance(l->graph, *l->registry);
  dir.write_provenance(prov);
  dir.log_line(version_line() + ": running '" + l->cfg.name + "' from " + l->cfg.file.string() +
               (l->cfg.variant.empty() ? "" : " variant " + l->cfg.variant) + ", seed " +
               std::to_string(l->cfg.clock.seed) + ", " + to_string(l->cfg.clock.mode) + " mode, " +
               std::to_string(l->cfg.clock.duration) + " s");
  for (const auto& n : l->graph.notes) dir.log_line(note_text(n));
  catch_stop_signals();
  if (!record_at_end) eo.checkpoint = [&dir](const RunResult& so_far) { dir.checkpoint(so_far); };
  eo.fault_event = [&dir](const FaultEvent& ev) { dir.fault_event(ev); };
  Engine engine(l->graph, std::move(eo));
  // run.db from here on, committed about once a second while the run goes
  // (after the nodes are built: a run that fails to configure has none).
  if (!record_at_end) {
    dir.begin_recording(l->graph, recorder);
    recorder.keep_in_memory(false);
  }
  RunResult r = engine.run();
  if (tty) std::fprintf(stderr, "\n");
  // A node may have loaded a BLAS of its own since (the policy's libtorch
  // brings its BLAS when its plugin loads, but another plugin may dlopen one).
  if (BlasInfo blas = detect_blas(); blas.loaded != prov.blas.loaded) {
    prov.blas = std::move(blas);
    dir.write_provenance(prov);
  }
  dir.log_line(std::string("run ") + to_string(r.status) + " at t = " +
               std::to_string(r.sim_time.seconds()) + " s after " + std::to_string(r.wall_seconds) +
               " s wall" + (r.message.empty() ? "" : ": " + r.message));
  dir.write_results(l->graph, r, recorder);
  if (const RunDatabaseStats* st = dir.recording_stats()) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "run.db: %llu commits, %llu rows, %.3f s in the writer thread, %.4f s handing "
                  "over on the run's thread",
                  static_cast<unsigned long long>(st->commits),
                  static_cast<unsigned long long>(st->rows), st->writer_seconds,
                  st->handoff_seconds);
    dir.log_line(line);
  }
  for (const auto& m : r.metric_conflicts)
    std::fprintf(stderr, "warning: %s (first one kept)\n", m.c_str());
  std::string video_line;
  bool video_failed = false;
  if (recorder_video) {
    try {
      const VideoStats vs = recorder_video->finish(r.sim_time);
      char line[300];
      std::snprintf(line, sizeof line,
                    "video: %s, %llu frames at %g fps, %dx%d, %s, %.2f s composing and encoding%s",
                    (dir.path() / "video.mp4").c_str(), static_cast<unsigned long long>(vs.frames),
                    l->graph.video.fps, vs.width, vs.height,
                    vs.codec == "avc1" ? "H.264" : "MPEG-4 part 2", vs.encode_seconds,
                    vs.dropped ? (", " + std::to_string(vs.dropped) + " frames dropped").c_str()
                               : "");
      video_line = line;
      dir.log_line(video_line);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      dir.log_line(std::string("error: ") + e.what());
      video_failed = true;
    }
  }
  std::string bag_line;
  bool bag_failed = false;
  if (recorder_bag) {
    try {
      const BagStats bs = recorder_bag->finish();
      char line[300];
      std::snprintf(
          line, sizeof line, "bag: %s, %llu messages from %zu outputs, %.1f MB (%s), %.2f s writing%s",
          (dir.path() / "run.bag").c_str(), static_cast<unsigned long long>(bs.messages),
          bs.per_topic.size(), static_cast<double>(bs.bytes) / 1e6, bag.compression.c_str(),
          bs.write_seconds,
          bs.dropped ? (", " + std::to_string(bs.dropped) + " messages dropped").c_str() : "");
      bag_line = line;
      dir.log_line(bag_line);
      if (bs.skipped) {
        const std::string w =
            "warning: bag: " + std::to_string(bs.skipped) +
            " messages did not convert and are not in the bag; the first: " + bs.skip_reason;
        std::fprintf(stderr, "%s\n", w.c_str());
        dir.log_line(w);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      dir.log_line(std::string("error: ") + e.what());
      bag_failed = true;
    }
  }

  if (!quiet) {
    std::printf("run '%s'%s seed %llu %s: %.2f s %s in %.2f s wall (%.1fx real time)\n",
                l->cfg.name.c_str(),
                l->cfg.variant.empty() ? "" : (" variant '" + l->cfg.variant + "'").c_str(),
                static_cast<unsigned long long>(l->cfg.clock.seed), to_string(r.status),
                r.sim_time.seconds(),
                l->cfg.clock.mode == ClockMode::kSim ? "of sim time" : "paced to the wall clock",
                r.wall_seconds, r.wall_seconds > 0 ? r.sim_time.seconds() / r.wall_seconds : 0.0);
    if (!r.message.empty()) std::printf("  %s\n", r.message.c_str());
    std::printf("  %-16s %-20s %9s %7s %9s %10s%s\n", "node", "type", "steps", "faults", "overruns",
                "max step", l->cfg.clock.mode == ClockMode::kRealtime ? "  deadline misses" : "");
    for (const auto& n : r.nodes) {
      std::printf(
          "  %-16s %-20s %9llu %7llu %9llu %10s", n.name.c_str(), n.type.c_str(),
          static_cast<unsigned long long>(n.steps), static_cast<unsigned long long>(n.faults),
          static_cast<unsigned long long>(n.overruns), human_seconds(n.max_step_seconds).c_str());
      if (l->cfg.clock.mode == ClockMode::kRealtime)
        std::printf("  %15llu", static_cast<unsigned long long>(n.deadline_misses));
      std::printf("%s\n", n.disabled ? "  (disabled after fault)" : "");
    }
    if (!r.ages.empty()) {
      // Realtime: each input's message age at its consumer's step (ages.csv).
      int width = static_cast<int>(std::strlen("message age (ms)"));
      std::vector<std::string> names;
      for (const auto& a : r.ages) {
        names.push_back(a.node + "." + a.input + " <- " + a.producer);
        width = std::max(width, static_cast<int>(names.back().size()));
      }
      std::printf("  %-*s %9s %9s %9s %9s %9s %9s\n", width, "message age (ms)", "count", "mean",
                  "p50", "p90", "p99", "max");
      for (std::size_t i = 0; i < r.ages.size(); ++i) {
        const auto& a = r.ages[i];
        std::printf("  %-*s %9llu", width, names[i].c_str(),
                    static_cast<unsigned long long>(a.count));
        if (a.count)
          std::printf(" %9.3f %9.3f %9.3f %9.3f %9.3f", a.mean_ms, a.p50_ms, a.p90_ms, a.p99_ms,
                      a.max_ms);
        if (a.negative)
          std::printf("  (%llu stamped after the step)", static_cast<unsigned long long>(a.negative));
        std::printf("\n");
      }
    }
    std::printf("  metrics:\n");
    int width = 0;
    for (const auto& [k, v] : r.metrics) width = std::max(width, static_cast<int>(k.size()));
    for (const auto& [k, v] : r.metrics)
      if (k.rfind("engine.", 0) != 0) std::printf("    %-*s %.6g\n", width, k.c_str(), v);
    if (!video_line.empty()) std::printf("  %s\n", video_line.c_str());
    if (!bag_line.empty()) std::printf("  %s\n", bag_line.c_str());
    std::printf("  run folder: %s\n", dir.path().c_str());
  }
  if (plots && draw_plots(dir.path()) != kExitOk) return kExitRunFailed;
  if ((video_failed || bag_failed) && r.status == RunStatus::kCompleted) return kExitRunFailed;
  return exit_status(r.status);
}

// `amflow report RUN --video`: run.db keeps no pixels, so the episode is
// simulated again from the run folder's pipeline.yaml (the resolved
// pipeline, seed included; runs are deterministic) with the video on, in a
// scratch folder inside RUN. The video joins RUN only if the re-run's
// metrics equal the recorded ones (wall-clock ones aside).
int render_video(const fs::path& dir) {
  const fs::path yaml = dir / "pipeline.yaml", metrics = dir / "metrics.json";
  if (!fs::exists(yaml) || !fs::exists(metrics)) {
    std::fprintf(stderr,
                 "error: %s: --video needs the run's pipeline.yaml and metrics.json (a run that "
                 "ended); this folder lacks %s\n",
                 dir.c_str(), fs::exists(yaml) ? "metrics.json" : "pipeline.yaml");
    return kExitInvalid;
  }
  const fs::path scratch = dir / ".video-rerun";
  std::error_code ec;
  fs::remove_all(scratch, ec);
  Common c;
  c.pipeline = yaml.string();
  // Relative file parameters (a checkpoint, a models folder) were resolved
  // against the folder of the pipeline file that set them; the resolved
  // pipeline.yaml keeps them as written, so that folder is searched too.
  if (fs::exists(dir / "run.db")) {
    const RunFolderSummary s = read_run_folder(dir);
    if (const auto it = s.info.find("pipeline_file"); it != s.info.end() && !it->second.empty()) {
      std::string path = fs::path(it->second).parent_path().string();
      if (const char* old = std::getenv("AMFLOW_DATA_PATH"); old && *old) path += ":" + std::string(old);
      setenv("AMFLOW_DATA_PATH", path.c_str(), 1);
    }
  }
  std::printf("re-running %s with the video on (run.db keeps no images)\n", dir.c_str());
  std::fflush(stdout);
  const int rc = cmd_run(c, "", scratch.string(), /*quiet=*/true, false, false,
                         /*record_at_end=*/true, /*video=*/true);
  auto read = [](const fs::path& f) {
    std::map<std::string, double> m;
    std::ifstream in(f);
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object())
      for (const auto& [k, v] : j.items())
        if (k.rfind("engine.", 0) != 0 && k.find("wall") == std::string::npos)
          m[k] = v.is_number() ? v.get<double>() : std::nan("");
    return m;
  };
  const auto before = read(metrics), after = read(scratch / "metrics.json");
  std::vector<std::string> differ;
  for (const auto& [k, v] : before) {
    const auto it = after.find(k);
    if (it == after.end() || !(it->second == v || (std::isnan(v) && std::isnan(it->second))))
      differ.push_back(k);
  }
  if (!fs::exists(scratch / "video.mp4") || rc != exit_status(RunStatus::kCompleted)) {
    std::fprintf(stderr, "error: the re-run made no video (exit status %d); its folder: %s\n", rc,
                 scratch.c_str());
    return kExitRunFailed;
  }
  if (before.empty() || !differ.empty()) {
    std::fprintf(stderr,
                 "error: the re-run did not reproduce the run (metrics that differ: %s); the "
                 "video is not the recorded episode. Was it made by another amflow build, or "
                 "does a node read the wall clock? Re-run folder kept: %s\n",
                 before.empty() ? "(no metrics in metrics.json)" : join(differ).c_str(),
                 scratch.c_str());
    return kExitRunFailed;
  }
  fs::rename(scratch / "video.mp4", dir / "video.mp4", ec);
  if (ec) {
    std::fprintf(stderr, "error: cannot move the video into %s: %s\n", dir.c_str(),
                 ec.message().c_str());
    return kExitRunFailed;
  }
  fs::remove_all(scratch, ec);
  std::printf("wrote %s (the re-run reproduced all %zu metrics)\n", (dir / "video.mp4").c_str(),
              before.size());
  return kExitOk;
}

// `amflow report DIR`: a run folder's summary (complete, interrupted or
// killed), then the plots of what it recorded.
// `amflow compare ... --video 3,7`: the videos of those seeds' runs, every
// variant (FOLDER/VARIANT/seedN/video.mp4), rendered as `report --video` does.
int compare_videos(const fs::path& folder, const std::vector<std::uint64_t>& seeds) {
  int rc = kExitOk;
  std::vector<fs::path> variants;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_directory()) variants.push_back(e.path());
  std::sort(variants.begin(), variants.end());
  for (std::uint64_t seed : seeds) {
    bool found = false;
    for (const auto& v : variants) {
      const fs::path run = v / ("seed" + std::to_string(seed));
      if (!fs::exists(run / "pipeline.yaml")) continue;
      found = true;
      if (const int r = render_video(run); r != kExitOk) rc = r;
    }
    if (!found) {
      std::fprintf(stderr, "error: --video: the comparison %s has no run of seed %llu\n",
                   folder.c_str(), static_cast<unsigned long long>(seed));
      rc = kExitInvalid;
    }
  }
  return rc;
}

int cmd_report(const fs::path& dir, bool no_plots, bool video = false) {
  if (video) {
    if (fs::exists(dir / "compare.json")) {
      std::fprintf(stderr,
                   "error: %s is a comparison folder: render its seeds' videos with `amflow "
                   "compare %s --video SEED,...`, or give one of its run folders\n",
                   dir.c_str(), dir.c_str());
      return kExitInvalid;
    }
    if (const int rc = render_video(dir); rc != kExitOk) return rc;
  }
  if (!fs::exists(dir / "compare.json")) {
    if (!fs::exists(dir / "run.db") && !fs::exists(dir / "pipeline.yaml")) {
      std::fprintf(stderr,
                   "error: %s is neither a run folder (pipeline.yaml, run.db) nor a comparison "
                   "folder (compare.json)\n",
                   dir.c_str());
      return kExitInvalid;
    }
    const RunFolderSummary s = read_run_folder(dir);
    std::fputs(summary_text(s).c_str(), stdout);
    std::fflush(stdout);
    if (!s.has_db) return no_plots ? kExitOk : kExitRunFailed;
  }
  return no_plots ? kExitOk : draw_plots(dir);
}

// The data folder: <exe>/../share/amflow, in the build tree (which copies
// share/*.py there) as in an install prefix.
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

nlohmann::json param_json(const ParamSpec& p) {
  nlohmann::json j;
  j["name"] = p.name;
  j["type"] = to_string(p.type);
  j["doc"] = p.doc;
  if (!p.unit.empty()) j["unit"] = p.unit;
  if (p.default_value)
    j["default"] = param_to_string(*p.default_value);
  else
    j["required"] = true;
  if (std::isfinite(p.min)) j["min"] = p.min;
  if (std::isfinite(p.max)) j["max"] = p.max;
  if (!p.choices.empty()) j["choices"] = p.choices;
  if (p.list_size >= 0) j["size"] = p.list_size;
  return j;
}

int cmd_plugins(bool json, const std::vector<std::string>& extra) {
  std::vector<SearchDir> search;
  for (const auto& e : extra) search.push_back({e, "--path"});
  for (auto& d : PluginRegistry::explain_search_path({})) search.push_back(std::move(d));
  std::vector<fs::path> dirs;
  for (const auto& d : search) dirs.push_back(d.path);
  PluginRegistry reg(dirs);
  auto errors = reg.load_all();
  std::map<const LoadedPlugin*, std::vector<PluginCommand>> commands;
  for (const auto& p : reg.plugins()) {
    try {
      commands[p.get()] = plugin_commands(p);
    } catch (const PluginError& e) {
      errors.push_back(e.what());
    }
  }
  if (json) {
    nlohmann::json j;
    j["search_path"] = nlohmann::json::array();
    for (const auto& d : reg.search_dirs()) j["search_path"].push_back(d.string());
    j["data_dir"] = data_dir().string();
    j["plugins"] = nlohmann::json::array();
    for (const auto& p : reg.plugins()) {
      nlohmann::json pj;
      pj["name"] = p->name;
      pj["version"] = p->version;
      pj["path"] = p->path.string();
      pj["commands"] = nlohmann::json::array();
      for (const auto& c : commands[p.get()])
        pj["commands"].push_back({{"name", c.name}, {"help", c.help}});
      pj["node_types"] = nlohmann::json::array();
      for (const auto& t : p->node_types) {
        const auto* e = reg.find_type(t);
        nlohmann::json tj;
        tj["name"] = t;
        tj["doc"] = e->spec.doc();
        if (e->spec.default_rate() > 0) tj["default_rate"] = e->spec.default_rate();
        tj["inputs"] = nlohmann::json::array();
        for (const auto& in : e->spec.inputs())
          tj["inputs"].push_back({{"name", in.name},
                                  {"type", std::string(in.type->name)},
                                  {"doc", in.doc},
                                  {"required", in.options.required},
                                  {"feedthrough", in.options.feedthrough},
                                  {"queue", in.options.queue}});
        tj["outputs"] = nlohmann::json::array();
        for (const auto& out : e->spec.outputs()) {
          tj["outputs"].push_back(
              {{"name", out.name}, {"type", std::string(out.type->name)}, {"doc", out.doc}});
          if (!out.unit.empty()) tj["outputs"].back()["unit"] = out.unit;
        }
        tj["params"] = nlohmann::json::array();
        for (const auto& pr : e->spec.params()) tj["params"].push_back(param_json(pr));
        pj["node_types"].push_back(tj);
      }
      j["plugins"].push_back(pj);
    }
    j["errors"] = errors;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("search path:\n");
  for (const auto& d : search)
    std::printf("  %s  (%s)%s\n", d.path.c_str(), d.origin.c_str(),
                fs::exists(d.path) ? "" : "  (missing)");
  std::printf("data folder:\n  %s%s\n", data_dir().c_str(),
              fs::exists(data_dir()) ? "" : "  (missing)");
  for (const auto& p : reg.plugins()) {
    std::printf("\nplugin %s %s  (%s)\n", p->name.c_str(), p->version.c_str(), p->path.c_str());
    for (const auto& c : commands[p.get()])
      std::printf("  command amflow %s\n    %s\n", c.name.c_str(), c.help.c_str());
    for (const auto& t : p->node_types) {
      const auto* e = reg.find_type(t);
      std::printf("  node type %s", t.c_str());
      if (e->spec.default_rate() > 0) std::printf("  (default rate %g Hz)", e->spec.default_rate());
      std::printf("\n    %s\n", e->spec.doc().c_str());
      for (const auto& in : e->spec.inputs())
        std::printf("    in  %-18s %-28s %s%s%s\n", in.name.c_str(),
                    std::string(in.type->name).c_str(), in.doc.c_str(),
                    in.options.required ? "" : " [optional]",
                    in.options.feedthrough ? "" : " [no feedthrough]");
      for (const auto& out : e->spec.outputs())
        std::printf("    out %-18s %-28s %s%s\n", out.name.c_str(),
                    std::string(out.type->name).c_str(), out.doc.c_str(),
                    out.unit.empty() ? "" : (" [" + out.unit + "]").c_str());
      for (const auto& pr : e->spec.params()) {
        std::string extra_text;
        auto num = [](double v) {
          char b[32];
          std::snprintf(b, sizeof b, "%g", v);
          return std::string(b);
        };
        if (std::isfinite(pr.min) || std::isfinite(pr.max))
          extra_text += " range [" + num(pr.min) + ", " + num(pr.max) + "]";
        if (!pr.choices.empty()) extra_text += " one of {" + join(pr.choices) + "}";
        std::printf("    param %-16s %-14s = %-12s %s%s%s\n", pr.name.c_str(), to_string(pr.type),
                    pr.default_value ? param_to_string(*pr.default_value).c_str() : "(required)",
                    pr.doc.c_str(), pr.unit.empty() ? "" : (" [" + pr.unit + "]").c_str(),
                    extra_text.c_str());
      }
    }
  }
  for (const auto& e : errors) std::fprintf(stderr, "\nerror: %s\n", e.c_str());
  return errors.empty() ? kExitOk : kExitInvalid;
}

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
    Common ci = c;
    ci.seed = seed + static_cast<std::uint64_t>(runs);
    const auto run_seed = static_cast<unsigned long long>(*ci.seed);
    auto l = load(ci, false, false);
    EngineOptions eo;
    eo.log.terminal_level = verbose ? LogLevel::kInfo : LogLevel::kWarn;
    eo.interrupted = [] { return g_interrupted.load(); };
    catch_stop_signals();
    Engine engine(l->graph, std::move(eo));
    const RunResult r = engine.run();
    ++runs;
    if (r.status == RunStatus::kInterrupted) {
      // The episode was cut short: its recording node discards it (it saves
      // only what the run finished), and what was saved before stays.
      std::fprintf(stderr,
                   "interrupted at seed %llu: %d demonstrations saved before it; run again with "
                   "--seed %llu to go on\n",
                   run_seed, saved, run_seed);
      return exit_status(r.status);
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

// The commands plugins contribute, from the default search path (every
// plugin there is loaded; their node types are not used). Plugins that fail
// to load contribute nothing; `amflow plugins` reports them.
CommandCatalog contributed_commands() {
  return find_commands(PluginRegistry::default_search_path({}));
}

bool is_builtin(const CLI::App& app, const std::string& name) {
  for (const auto* sub : app.get_subcommands({}))
    if (sub->get_name() == name) return true;
  return false;
}

// For `amflow --help`: the contributed commands, with their plugin.
std::string contributed_help(const CLI::App& app) {
  const auto catalog = contributed_commands();
  std::vector<const PluginCommand*> shown;
  std::size_t width = 0;
  for (const auto& cmd : catalog.commands)
    if (!is_builtin(app, cmd.name)) {
      shown.push_back(&cmd);
      width = std::max(width, cmd.name.size());
    }
  if (shown.empty()) return "Commands from plugins: none found (see `amflow plugins`)";
  std::string s = "Commands from plugins (amflow NAME --help for their options):";
  for (const auto* cmd : shown)
    s += "\n  " + cmd->name + std::string(width - cmd->name.size() + 2, ' ') + cmd->help +
         " [plugin " + cmd->plugin->name + "]";
  return s;
}

// `amflow NAME ...` where NAME is no built-in: a plugin's command, or an
// error naming NAME with the commands there are.
int run_contributed(const CLI::App& app, int argc, char** argv) {
  const std::string name = argv[1];
  const auto catalog = contributed_commands();
  if (const auto* cmd = catalog.find(name)) {
    std::fflush(stdout);
    return run_command(*cmd, std::vector<std::string>(argv + 2, argv + argc));
  }
  std::vector<std::string> names, shown;  // "echo", "echo (some_plugin)"
  for (const auto* sub : app.get_subcommands({})) {
    names.push_back(sub->get_name());
    shown.push_back(sub->get_name());
  }
  for (const auto& cmd : catalog.commands)
    if (!is_builtin(app, cmd.name)) {
      names.push_back(cmd.name);
      shown.push_back(cmd.name + " (" + cmd.plugin->name + ")");
    }
  std::fprintf(stderr, "error: unknown command '%s'%s\n  commands: %s\n  (amflow --help)\n",
               name.c_str(), did_you_mean(name, names).c_str(), join(shown).c_str());
  return kExitInvalid;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"amflow " AMFLOW_SDK_VERSION
               ": dataflow engine for aerial manipulation.\n"
               "Exit status: 0 success, 1 the run failed (a node faulted), 2 invalid input."};
  app.require_subcommand(1);
  app.footer([&app] { return contributed_help(app); });
  const BuildInfo& build = build_info();
  app.set_version_flag("--version",
                       version_line(build) + "\n  SDK " AMFLOW_SDK_VERSION ", ABI " +
                           std::to_string(AMFLOW_SDK_ABI_VERSION) + "; " + build.compiler + ", " +
                           (build.build_type.empty() ? "no build type" : build.build_type));

  Common run_c, check_c, graph_c;
  std::string out_root = "runs", graph_out, run_dir;
  CompareOptions cmp;
  std::vector<std::string> cmp_only_csv;
  bool quiet = false, verbose = false, json = false, plots = false, no_plots = false;
  std::string report_dir;
  std::vector<std::string> plugin_dirs;

  auto* run = app.add_subcommand("run", "Run a pipeline and write its run folder");
  run_c.add(run);
  run->add_option("--out", out_root, "Root folder of run folders")->capture_default_str();
  run->add_flag("-q,--quiet", quiet, "No progress and no summary");
  run->add_flag("-v,--verbose", verbose, "Show nodes' info log lines on the terminal");
  run->add_flag("--plots", plots,
                "Draw plots/*.png into the run folder (needs python3-matplotlib)");
  bool run_video = false;
  run->add_flag("--video", run_video,
                "Write video.mp4: the views the pipeline's 'video:' section names, with time, "
                "phase and success");
  BagRequest run_bag;
  run->add_flag("--bag", run_bag.on,
                "Write run.bag, a ROS 1 bag of the recorded outputs and the sensors, with "
                "images' pixels and clouds' points (docs/ros.md; needs ROS 1)");
  run->add_option("--bag-compression", run_bag.compression,
                  "The bag's chunk compression: none, lz4 or bz2")
      ->capture_default_str();
  run->add_option("--bag-topics", run_bag.topics,
                  "Record these outputs (NODE.OUTPUT,...) instead of the default ones")
      ->delimiter(',');
  run->add_option("--run-dir", run_dir,
                  "Write the run into exactly this folder (instead of OUT/NAME/TIME-seedN)");
  bool record_at_end = false;
  run->add_flag("--record-at-end", record_at_end,
                "Write run.db only when the run ends, not while it goes (a crash then loses "
                "the recording)");
  auto* check = app.add_subcommand(
      "check", "Validate a pipeline: plugins, types, ports, rates, loops, parameters");
  check_c.add(check);
  auto* graph = app.add_subcommand("graph", "Print the resolved graph in Graphviz DOT");
  graph_c.add(graph);
  graph->add_option("-o,--output", graph_out, "Write to a file instead of stdout");
  auto* compare = app.add_subcommand(
      "compare", "Run variants of a pipeline on the same seeds and compare their metrics");
  std::string cmp_pipeline, cmp_out = "runs", cmp_dir, cmp_executor = "local";
  compare
      ->add_option("pipeline", cmp_pipeline,
                   "Pipeline YAML file, or a comparison folder to finish or grow")
      ->required();
  compare->add_option("--variants", cmp_only_csv, "Pipeline variants to compare (default: all)")
      ->delimiter(',');
  compare->add_option("--variant", cmp.adhoc,
                      "Ad-hoc variant NAME:KEY=VALUE[,KEY=VALUE...] (repeatable)");
  compare->add_option("--grid", cmp.grid,
                      "Grid axis KEY=V1,V2,... (repeatable): the variants are the product of "
                      "the axes (crossed with --variants when given)");
  compare->add_option("--set", cmp.sets, "Override for every variant: KEY.PATH=VALUE (repeatable)");
  compare
      ->add_option_function<int>(
          "--seeds", [&cmp](const int& n) { cmp.seeds = n; },
          "Paired seeds (default 10); on a comparison folder, grows it to this many")
      ->check(kCountValidator);
  compare
      ->add_option_function<std::uint64_t>(
          "--seed", [&cmp](const std::uint64_t& v) { cmp.first_seed = v; },
          "First seed (default: the pipeline's clock.seed)")
      ->check(kSeedValidator);
  compare->add_option("--dir", cmp_dir,
                      "The comparison's folder: made if new, finished or grown if it holds "
                      "this comparison (default: OUT/NAME/compare-TIME)");
  compare->add_flag("--rerun-failed", cmp.rerun_failed,
                    "Run the comparison's failed runs again");
  compare
      ->add_option("--metrics", cmp.metrics,
                   "The metrics to test and table, e.g. success,norm_ee_error (the Holm family; "
                   "default: all)")
      ->delimiter(',');
  compare->add_flag("--summary-only", cmp.summary_only,
                    "Run nothing: summarise the seeds of a comparison folder whose runs have "
                    "all ended (a partial summary of one still running)");
  compare->add_flag("--allow-other-build", cmp.allow_other_build,
                    "Add runs of this amflow build to a comparison another build started");
  compare->add_option("-j,--jobs", cmp.exec.jobs, "Runs in parallel (local executor)")
      ->capture_default_str()
      ->check(kCountValidator);
  compare
      ->add_option("--timeout", cmp.exec.timeout_s,
                   "Time limit of one run in seconds (0: none); a run over it is a failure")
      ->check(CLI::NonNegativeNumber);
  compare->add_option("--executor", cmp_executor, "Where the runs run")
      ->capture_default_str()
      ->check(CLI::IsMember({"local", "slurm"}));
  compare->add_option("--partition", cmp.exec.partition, "Slurm partition (default: the cluster's)");
  compare->add_option("--array-limit", cmp.exec.array_limit,
                      "Slurm: at most this many runs at once (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  compare->add_option("--sbatch-arg", cmp.exec.sbatch_args,
                      "Further sbatch option, as it is (repeatable), e.g. --sbatch-arg=--qos=low")
      ->allow_extra_args(false);
  compare->add_option("--out", cmp_out, "Root folder of new comparison folders")
      ->capture_default_str();
  compare->add_flag("--no-plots", no_plots, "Skip the plots");
  bool cmp_bag = false;
  compare->add_flag("--bag", cmp_bag,
                    "Write run.bag (a ROS 1 bag, as `run --bag`) in every run this invocation "
                    "starts");
  std::string cmp_bag_compression;
  compare
      ->add_option("--bag-compression", cmp_bag_compression,
                   "With --bag: the bags' chunk compression, none, lz4 (run's default) or bz2")
      ->check(CLI::IsMember({"none", "lz4", "bz2"}));
  std::vector<std::uint64_t> cmp_video;
  compare
      ->add_option("--video", cmp_video,
                   "Render the videos of these seeds (every variant) once the runs have ended")
      ->delimiter(',');
  std::string task_file;
  std::size_t task_index = 0;
  auto* task = app.add_subcommand("compare-task", "One run of a comparison (a Slurm array task)");
  task->group("");  // internal: written into the array's batch script
  task->add_option("tasks", task_file)->required();
  task->add_option("index", task_index)->required();
  auto* report =
      app.add_subcommand("report", "Draw the plots of a run folder or a comparison folder");
  report
      ->add_option("dir", report_dir,
                   "Run folder (with run.db) or comparison folder (with compare.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  bool report_no_plots = false;
  report->add_flag("--no-plots", report_no_plots, "Only the summary of a run folder");
  bool report_video = false;
  report->add_flag("--video", report_video,
                   "Write the run's video.mp4 (simulates the run again: run.db keeps no images)");
  Common collect_c;
  int collect_demos = 0, collect_max_runs = 0;
  bool collect_verbose = false;
  auto* collect = app.add_subcommand(
      "collect",
      "Record demonstrations: run a recording pipeline on successive seeds until N runs "
      "were kept (a node sets the metric collect.saved; docs/plugins.md)");
  collect_c.add(collect);
  collect->add_option("--demos", collect_demos, "Demonstrations to save")
      ->required()
      ->check(kCountValidator);
  collect->add_option("--max-runs", collect_max_runs,
                      "Give up after this many runs (default 2N + 10)");
  collect->add_flag("-v,--verbose", collect_verbose, "Show nodes' info log lines");
  auto* exp = app.add_subcommand("export", "Write a run folder's recordings in other tools' formats");
  exp->require_subcommand(1);
  auto* exp_tum = exp->add_subcommand(
      "tum", "Pose and base-state series as TUM trajectories (t x y z qx qy qz qw), for evo");
  fs::path tum_run;
  std::string tum_out;
  std::vector<std::string> tum_series;
  double tum_from = 0.0;
  exp_tum->add_option("run", tum_run, "Run folder (with run.db)")
      ->required()
      ->check(CLI::ExistingDirectory);
  exp_tum->add_option("--series", tum_series,
                      "Recorded topic to write (repeatable; default: every pose series)");
  exp_tum->add_option("--from", tum_from, "Leave out samples before this time, s")
      ->check(CLI::NonNegativeNumber);
  exp_tum->add_option("--dir", tum_out, "Output folder (default: RUN/tum)");
  auto* plugins = app.add_subcommand("plugins", "List plugins, node types, ports and parameters");
  plugins->add_flag("--json", json, "Machine-readable output");
  plugins->add_option("--path", plugin_dirs, "Extra folder to search first (repeatable)");

  // A first argument that is no option and no built-in names a plugin's command.
  if (argc >= 2 && argv[1][0] != '-' && !is_builtin(app, argv[1])) {
    try {
      return run_contributed(app, argc, argv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return kExitInvalid;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitInvalid;
  }
  try {
    if (*run)
      return cmd_run(run_c, out_root, run_dir, quiet, verbose, plots, record_at_end, run_video,
                     run_bag);
    if (*report) return cmd_report(report_dir, report_no_plots, report_video);
    if (*exp_tum) {
      const fs::path out = tum_out.empty() ? tum_run / "tum" : fs::path(tum_out);
      try {
        for (const TumFile& f : export_tum(tum_run, out, tum_series, tum_from))
          std::printf("wrote %s: %zu poses of %s%s\n", f.file.c_str(), f.rows, f.topic.c_str(),
                      f.skipped ? (" (" + std::to_string(f.skipped) + " left out)").c_str() : "");
      } catch (const std::runtime_error& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return kExitInvalid;
      }
      return kExitOk;
    }
    if (*task) return run_compare_task(task_file, task_index);
    if (*compare) {
      cmp.pipeline = cmp_pipeline;
      cmp.only = cmp_only_csv;
      cmp.out_root = cmp_out;
      cmp.dir = cmp_dir;
      cmp.exec.kind = cmp_executor == "slurm" ? ExecutorOptions::Kind::kSlurm
                                              : ExecutorOptions::Kind::kLocal;
      if (cmp_bag) {
        if (const std::string why = BagRecorder::unavailable(); !why.empty()) {
          std::fprintf(stderr, "error: --bag: %s\n", why.c_str());
          return kExitInvalid;
        }
        cmp.run_flags.push_back("--bag");
        if (!cmp_bag_compression.empty()) {
          cmp.run_flags.push_back("--bag-compression");
          cmp.run_flags.push_back(cmp_bag_compression);
        }
      } else if (!cmp_bag_compression.empty()) {
        std::fprintf(stderr, "error: --bag-compression needs --bag\n");
        return kExitInvalid;
      }
      std::error_code ec;
      cmp.exe = fs::read_symlink("/proc/self/exe", ec);
      if (ec) cmp.exe = argv[0];
      fs::path folder;
      const int rc = run_compare(cmp, &folder);
      if (rc == 130) return rc;  // interrupted: it said how to continue
      std::ifstream md(folder / "compare.md");
      std::cout << md.rdbuf() << "\nwrote " << (folder / "compare.json").string()
                << " and compare.md\n";
      std::cout.flush();
      if (!no_plots && draw_plots(folder) != kExitOk) return kExitRunFailed;
      if (!cmp_video.empty()) {
        if (const int vr = compare_videos(folder, cmp_video); vr != kExitOk) return vr;
      }
      return rc;
    }
    if (*check) return cmd_check(check_c);
    if (*collect) return cmd_collect(collect_c, collect_demos, collect_max_runs, collect_verbose);
    if (*graph) return cmd_graph(graph_c, graph_out);
    if (*plugins) return cmd_plugins(json, plugin_dirs);
  } catch (const ConfigurationError& e) {
    return report_config_error(e);
  } catch (const PluginError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitInvalid;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitRunFailed;
  }
  return kExitInvalid;
}
