// `amflow report DIR`: a run folder's summary and plots; `--video` simulates
// the run again (RunSession) to film it. Also compare's `--video SEED,...`.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "amflow/framework/run_dir.hpp"
#include "amflow/framework/run_session.hpp"
#include "cli.hpp"

namespace fs = std::filesystem;

namespace amflow::cli {

namespace {

// The resolved pipeline of a run folder, run again into `scratch` with the
// video on and run.db written at the end; the exit status.
int rerun_with_video(const fs::path& yaml, const fs::path& scratch) {
  RunRequest req;
  req.pipeline = yaml;
  req.run_dir = scratch;
  req.record_while_running = false;
  req.sinks.push_back({"video", {}});
  req.interrupted = [] { return g_interrupted.load(); };
  RunSession session(std::move(req));
  catch_stop_signals();
  try {
    const RunOutcome& out = session.run();
    for (const SinkOutcome& s : out.sinks)
      if (s.failed) std::fprintf(stderr, "error: %s\n", s.error.c_str());
    return out.exit_status(stop_signal());
  } catch (const RunRefused& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return e.exit_status();
  }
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
  // Relative file parameters (a checkpoint, a models folder) were resolved
  // against the folder of the pipeline file that set them; the resolved
  // pipeline.yaml keeps them as written, so that folder is searched too.
  if (fs::exists(dir / "run.db")) {
    const RunFolderSummary s = read_run_folder(dir);
    if (const auto it = s.info.find("pipeline_file"); it != s.info.end() && !it->second.empty()) {
      std::string path = fs::path(it->second).parent_path().string();
      if (const char* old = std::getenv("AMFLOW_DATA_PATH"); old && *old)
        path += ":" + std::string(old);
      setenv("AMFLOW_DATA_PATH", path.c_str(), 1);
    }
  }
  std::printf("re-running %s with the video on (run.db keeps no images)\n", dir.c_str());
  std::fflush(stdout);
  const int rc = rerun_with_video(yaml, scratch);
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
  if (!fs::exists(scratch / "video.mp4") || rc != kExitOk) {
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
}  // namespace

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

namespace {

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

}  // namespace

Command add_report(CLI::App& app) {
  struct Args {
    std::string dir;
    bool no_plots = false, video = false;
  };
  auto a = std::make_shared<Args>();
  auto* report =
      app.add_subcommand("report", "Draw the plots of a run folder or a comparison folder");
  report
      ->add_option("dir", a->dir,
                   "Run folder (with run.db) or comparison folder (with compare.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  report->add_flag("--no-plots", a->no_plots, "Only the summary of a run folder");
  report->add_flag("--video", a->video,
                   "Write the run's video.mp4 (simulates the run again: run.db keeps no images)");
  return {report, [a] { return cmd_report(a->dir, a->no_plots, a->video); }};
}

}  // namespace amflow::cli
