#pragma once
// Shared by the parts of `amflow compare`: planning and resuming
// (compare.cpp), executing (compare_exec.cpp, compare_slurm.cpp) and
// summarising (compare_report.cpp).

#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "amflow/framework/compare.hpp"
#include "amflow/framework/diagnostics.hpp"

namespace amflow::cmp {

namespace fs = std::filesystem;

Loc cli_loc(const std::string& what);

/// One (variant, seed) run and, once known, how it ended (its status.json).
struct Job {
  std::size_t variant = 0;
  std::uint64_t seed = 0;
  fs::path dir;
  bool has_status = false;  ///< status.json read (the run ended, one way or another)
  int status = -1;          ///< exit status; 128 + signal for a killed run
  bool timed_out = false;
  std::string lost;  ///< the executor lost the run: why, in words
};

/// What a comparison runs: plan.json, plus the jobs.
struct Plan {
  std::string pipeline;  ///< as written in plan.json (the path it was started with)
  std::string name;
  std::vector<std::string> sets;
  std::vector<CompareVariant> variants;
  std::vector<std::string> digests;  ///< per variant: hash of its resolved pipeline
  std::uint64_t seed0 = 0;
  std::size_t nseeds = 0;
  nlohmann::ordered_json build;  ///< the amflow build that started it
  fs::path dir;
  std::vector<Job> jobs;  ///< seed-major: jobs[s * variants + v]
  std::vector<std::string> focus;  ///< --metrics: the metrics to test (empty: all)
  std::size_t planned_seeds = 0;  ///< a partial summary (--summary-only): the plan's, > nseeds
  /// CompareOptions::run_flags: added to this invocation's runs, not in plan.json.
  std::vector<std::string> run_flags;
};

/// The files of a comparison folder.
inline fs::path plan_file(const fs::path& dir) { return dir / "plan.json"; }
inline fs::path status_file(const Job& j) { return j.dir / "status.json"; }
inline fs::path output_file(const Job& j) { return j.dir / "output.txt"; }

/// Reads a comparison folder's plan.json (not its jobs). @throws
/// ConfigurationError naming the file and the key.
Plan read_plan(const fs::path& dir);

/// The `amflow run` command line of a job.
std::vector<std::string> run_argv(const fs::path& exe, const Plan& plan, const Job& j);

/// What ended a run, written by whoever watched it (the local pool, or the
/// Slurm task itself). Written to a temporary file and renamed: a status
/// file is complete or absent.
struct RunStatus {
  int exit_status = -1;
  bool timed_out = false;
  double seconds = 0;
  std::string executor;  ///< "local", "slurm"
  std::string lost;      ///< non-empty: the run never reported (why)
  nlohmann::ordered_json extra = nlohmann::ordered_json::object();
};
void write_status(const fs::path& file, const RunStatus& s);
/// Fills the job's outcome from its status.json; false if there is none.
bool read_status(Job& j);

/// Starts one run in its own process group, output to output.txt; the run
/// is killed if this process dies. Returns its pid. @throws std::runtime_error
pid_t spawn_run(const std::vector<std::string>& argv, const fs::path& output);

/// Set by SIGINT, SIGTERM and SIGHUP while a comparison executes.
extern std::atomic<bool> g_interrupted;

/// Executors: run the jobs at `todo`, writing each one's status.json.
/// Return false if interrupted (the jobs that finished have their status).
/// @throws ConfigurationError when a run rejects its input (exit status 2)
bool execute_local(const CompareOptions& opts, Plan& plan, const std::vector<std::size_t>& todo);
/// @throws ConfigurationError when Slurm's commands are missing or sbatch refuses
bool execute_slurm(const CompareOptions& opts, Plan& plan, const std::vector<std::size_t>& todo);

/// The last `keep` non-empty lines of a text file, long lines cut.
std::vector<std::string> output_tail(const fs::path& file, std::size_t keep = 6);

/// Writes compare.json and compare.md from the jobs' folders; returns the
/// number of failed runs.
std::size_t write_summary(const Plan& plan);

std::string fmt(double v, int prec = 4);

}  // namespace amflow::cmp
