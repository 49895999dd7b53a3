#pragma once
/// @file
/// `amflow compare`: the same pipeline under several variants on the same
/// seeds (paired), run in parallel processes or as a Slurm job array,
/// summarised with confidence intervals and paired significance tests.
///
/// A comparison lives in one folder: plan.json (what it compares), one run
/// folder per (variant, seed) with the run's status.json, and the summary
/// (compare.json, compare.md). Pointing `amflow compare` at an existing
/// folder finishes what is missing, optionally re-runs failures, and can add
/// seeds; interrupting it loses no finished run.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace amflow {

struct CompareVariant {
  std::string name;               ///< also its folder's name
  std::string pipeline_variant;   ///< the `variants:` entry it starts from ("": none)
  std::vector<std::string> sets;  ///< key=value overrides on top (ad hoc, a grid point)
};

/// Where and how the runs are executed (not part of what is compared: a
/// comparison may be started locally and finished on Slurm).
struct ExecutorOptions {
  enum class Kind { kLocal, kSlurm } kind = Kind::kLocal;
  int jobs = 1;           ///< local: runs in parallel
  int array_limit = 0;    ///< Slurm: at most this many tasks at once (`--array=...%N`; 0: no limit)
  double timeout_s = 0;   ///< per run; 0: none. Slurm: the array's --time (rounded up to minutes)
  std::string partition;  ///< Slurm --partition (empty: the cluster's default)
  std::vector<std::string> sbatch_args;  ///< further sbatch options, passed as they are
  double poll_s = 2.0;                   ///< Slurm: how often the queue is read
  /// Slurm: the amflow executable whose `compare-task` runs each array task
  /// (empty: CompareOptions::exe); it must be at that path on the nodes.
  std::filesystem::path task_exe;
};

struct CompareOptions {
  /// A pipeline YAML file (a new comparison, or `dir` named below), or an
  /// existing comparison folder (resume: the folder's plan.json says what).
  std::filesystem::path pipeline;
  std::vector<std::string> sets;   ///< applied to every variant
  std::vector<std::string> only;   ///< pipeline variants to use (empty: all)
  std::vector<std::string> adhoc;  ///< "name:key=value,key=value"
  std::vector<std::string> grid;   ///< "key=v1,v2,..." each; variants are their product
  std::optional<int> seeds;        ///< none: 10 for a new comparison, the folder's on resume
  std::optional<std::uint64_t> first_seed;  ///< none: the pipeline's clock.seed
  std::filesystem::path out_root = "runs";
  std::filesystem::path dir;       ///< exactly this folder (new if it has no plan.json)
  bool rerun_failed = false;       ///< resume: run the failed runs again
  bool allow_other_build = false;  ///< resume: accept runs of another amflow build
  /// Run nothing: summarise the seeds whose runs have all ended (a
  /// comparison still running, or interrupted), as a partial summary.
  bool summary_only = false;
  /// The metrics to test and table, in this order (the Holm family); empty:
  /// every metric. The others stay in compare.json, described, untested.
  std::vector<std::string> metrics;
  /// Further `amflow run` options for the runs this invocation starts
  /// (`--bag`); output options only, not in plan.json (they do not change
  /// the runs' metrics).
  std::vector<std::string> run_flags;
  ExecutorOptions exec;
  std::filesystem::path exe;  ///< the amflow executable to run
  bool progress = true;
};

/// Parses "name:key=value,key=value" (commas inside [] or {} do not split).
/// @throws ConfigurationError
CompareVariant parse_adhoc_variant(const std::string& spec);

/// The variants of a grid: the product of "key=v1,v2,..." specs, first key
/// slowest, each named by the keys' shortest distinct suffixes and values
/// ("kp=10+kd=3"). @throws ConfigurationError for a spec without values
std::vector<CompareVariant> grid_variants(const std::vector<std::string>& specs);

/// Runs (or resumes) the comparison and writes compare.json and compare.md
/// into its folder (returned through `folder` as soon as it is known): a
/// new one is `<out_root>/<name>/compare-<timestamp>/` unless `dir` is set.
/// Returns the process exit status: 0 if every run completed, 1 if some
/// failed, 130 if interrupted (the finished runs are kept). @throws
/// ConfigurationError for invalid input, before any run starts
int run_compare(const CompareOptions& opts, std::filesystem::path* folder);

/// The body of one Slurm array task (`amflow compare-task TASKS INDEX`):
/// runs the job at INDEX of the task list and writes its status.json.
/// Returns the run's exit status.
int run_compare_task(const std::filesystem::path& tasks, std::size_t index);

}  // namespace amflow
