// `amflow compare`: variants of a pipeline on paired seeds, run locally or on
// Slurm, with their statistics; and `compare-task`, one run of a Slurm array.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "amflow/framework/compare.hpp"
#include "cli.hpp"

namespace fs = std::filesystem;

namespace amflow::cli {

namespace {

struct CompareArgs {
  CompareOptions cmp;
  std::vector<std::string> only;
  std::string pipeline, out = "runs", dir, executor = "local";
  bool no_plots = false;
  std::vector<std::uint64_t> video;
};

int cmd_compare(CompareArgs& a, const std::vector<std::string>& extras, const char* argv0) {
  CompareOptions& cmp = a.cmp;
  cmp.pipeline = a.pipeline;
  cmp.only = a.only;
  cmp.out_root = a.out;
  cmp.dir = a.dir;
  cmp.exec.kind =
      a.executor == "slurm" ? ExecutorOptions::Kind::kSlurm : ExecutorOptions::Kind::kLocal;
  // Plugins' sinks (--bag ...) go to every run this invocation starts.
  if (!extras.empty()) {
    try {
      for (const std::string& t : parse_sink_args(extras).tokens) cmp.run_flags.push_back(t);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "error: compare: %s\n", e.what());
      return kExitInvalid;
    }
  }
  std::error_code ec;
  cmp.exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) cmp.exe = argv0;
  fs::path folder;
  const int rc = run_compare(cmp, &folder);
  if (rc == 130) return rc;  // interrupted: it said how to continue
  std::ifstream md(folder / "compare.md");
  std::cout << md.rdbuf() << "\nwrote " << (folder / "compare.json").string()
            << " and compare.md\n";
  std::cout.flush();
  if (!a.no_plots && draw_plots(folder) != kExitOk) return kExitRunFailed;
  if (!a.video.empty())
    if (const int vr = compare_videos(folder, a.video); vr != kExitOk) return vr;
  return rc;
}

}  // namespace

Command add_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto* compare = app.add_subcommand(
      "compare", "Run variants of a pipeline on the same seeds and compare their metrics");
  compare
      ->add_option("pipeline", a->pipeline,
                   "Pipeline YAML file, or a comparison folder to finish or grow")
      ->required();
  compare->add_option("--variants", a->only, "Pipeline variants to compare (default: all)")
      ->delimiter(',');
  compare->add_option("--variant", a->cmp.adhoc,
                      "Ad-hoc variant NAME:KEY=VALUE[,KEY=VALUE...] (repeatable)");
  compare->add_option("--grid", a->cmp.grid,
                      "Grid axis KEY=V1,V2,... (repeatable): the variants are the product of "
                      "the axes (crossed with --variants when given)");
  compare->add_option("--set", a->cmp.sets,
                      "Override for every variant: KEY.PATH=VALUE (repeatable)");
  compare
      ->add_option_function<int>(
          "--seeds", [a](const int& n) { a->cmp.seeds = n; },
          "Paired seeds (default 10); on a comparison folder, grows it to this many")
      ->check(kCountValidator);
  compare
      ->add_option_function<std::uint64_t>(
          "--seed", [a](const std::uint64_t& v) { a->cmp.first_seed = v; },
          "First seed (default: the pipeline's clock.seed)")
      ->check(kSeedValidator);
  compare->add_option("--dir", a->dir,
                      "The comparison's folder: made if new, finished or grown if it holds "
                      "this comparison (default: OUT/NAME/compare-TIME)");
  compare->add_flag("--rerun-failed", a->cmp.rerun_failed,
                    "Run the comparison's failed runs again");
  compare
      ->add_option("--metrics", a->cmp.metrics,
                   "The metrics to test and table, e.g. success,norm_ee_error (the Holm family; "
                   "default: all)")
      ->delimiter(',');
  compare->add_flag("--summary-only", a->cmp.summary_only,
                    "Run nothing: summarise the seeds of a comparison folder whose runs have "
                    "all ended (a partial summary of one still running)");
  compare->add_flag("--allow-other-build", a->cmp.allow_other_build,
                    "Add runs of this amflow build to a comparison another build started");
  compare->add_option("-j,--jobs", a->cmp.exec.jobs, "Runs in parallel (local executor)")
      ->capture_default_str()
      ->check(kCountValidator);
  compare
      ->add_option("--timeout", a->cmp.exec.timeout_s,
                   "Time limit of one run in seconds (0: none); a run over it is a failure")
      ->check(CLI::NonNegativeNumber);
  compare->add_option("--executor", a->executor, "Where the runs run")
      ->capture_default_str()
      ->check(CLI::IsMember({"local", "slurm"}));
  compare->add_option("--partition", a->cmp.exec.partition,
                      "Slurm partition (default: the cluster's)");
  compare
      ->add_option("--array-limit", a->cmp.exec.array_limit,
                   "Slurm: at most this many runs at once (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  compare
      ->add_option("--sbatch-arg", a->cmp.exec.sbatch_args,
                   "Further sbatch option, as it is (repeatable), e.g. --sbatch-arg=--qos=low")
      ->allow_extra_args(false);
  compare->add_option("--out", a->out, "Root folder of new comparison folders")
      ->capture_default_str();
  compare->add_flag("--no-plots", a->no_plots, "Skip the plots");
  compare
      ->add_option("--video", a->video,
                   "Render the videos of these seeds (every variant) once the runs have ended")
      ->delimiter(',');
  compare->allow_extras();
  compare->footer([] { return sink_help(); });
  return {compare, [a, compare] { return cmd_compare(*a, compare->remaining(), "amflow"); }};
}

Command add_compare_task(CLI::App& app) {
  struct Args {
    std::string file;
    std::size_t index = 0;
  };
  auto a = std::make_shared<Args>();
  auto* task = app.add_subcommand("compare-task", "One run of a comparison (a Slurm array task)");
  task->group("");  // internal: written into the array's batch script
  task->add_option("tasks", a->file)->required();
  task->add_option("index", a->index)->required();
  return {task, [a] { return run_compare_task(a->file, a->index); }};
}

}  // namespace amflow::cli
