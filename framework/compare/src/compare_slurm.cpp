// `amflow compare --executor slurm`: the runs as Slurm job arrays. Each
// array task runs `amflow compare-task TASKS INDEX`, which starts the run
// exactly as the local pool does and writes its status.json; this process
// follows the queue and, for a task that ended without a status (time
// limit, cancelled, node failure), records Slurm's verdict instead.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "compare_internal.hpp"

extern char** environ;

namespace amflow::cmp {

namespace {

/// The executable `name` on $PATH, or empty.
fs::path find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string d; std::getline(ss, d, ':');) {
    if (d.empty()) continue;
    const fs::path p = fs::path(d) / name;
    if (access(p.c_str(), X_OK) == 0 && fs::is_regular_file(p)) return p;
  }
  return {};
}

struct Captured {
  int status = -1;
  std::string out;  ///< stdout and stderr together
};

/// Runs a command to its end, capturing what it prints.
Captured capture(const std::vector<std::string>& argv) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> args = argv;
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  Captured c;
  if (rc != 0) {
    close(fds[0]);
    c.out = std::string("cannot start ") + argv[0] + ": " + std::strerror(rc);
    return c;
  }
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    c.out.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  return c;
}

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

/// For a shell script: 'text' with its single quotes escaped.
std::string sh_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Slurm's verdict on a task that wrote no status: its JobState and
/// ExitCode ("code:signal") from `scontrol show job`.
struct Verdict {
  std::string state = "unknown";
  int exit_code = -1, signal = 0;
};

Verdict task_verdict(const fs::path& scontrol, const std::string& task) {
  Verdict v;
  const auto c = capture({scontrol.string(), "show", "job", "-o", task});
  if (c.status != 0) return v;
  std::istringstream ss(c.out);
  for (std::string field; ss >> field;) {
    if (field.rfind("JobState=", 0) == 0) v.state = field.substr(9);
    if (field.rfind("ExitCode=", 0) == 0) {
      const std::string e = field.substr(9);
      const auto colon = e.find(':');
      try {
        v.exit_code = std::stoi(e.substr(0, colon));
        if (colon != std::string::npos) v.signal = std::stoi(e.substr(colon + 1));
      } catch (const std::exception&) {
      }
    }
  }
  return v;
}

/// Sleeps up to `s` seconds; returns early when interrupted.
void nap(double s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  while (!g_interrupted && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
}

constexpr std::size_t kMaxArray = 1000;  ///< Slurm's default MaxArraySize is 1001

/// Slurm's client commands, found on the PATH.
struct SlurmCommands {
  fs::path sbatch, squeue, scancel, scontrol;
};

/// @throws ConfigurationError naming the first command missing.
SlurmCommands find_slurm() {
  SlurmCommands c{find_on_path("sbatch"), find_on_path("squeue"), find_on_path("scancel"),
                  find_on_path("scontrol")};
  if (c.sbatch.empty() || c.squeue.empty() || c.scancel.empty() || c.scontrol.empty())
    throw ConfigurationError(
        cli_loc("--executor slurm"), "",
        std::string("no ") +
            (c.sbatch.empty()    ? "sbatch"
             : c.squeue.empty()  ? "squeue"
             : c.scancel.empty() ? "scancel"
                                 : "scontrol") +
            " on the PATH (" + (std::getenv("PATH") ? std::getenv("PATH") : "") +
            "): the Slurm executor needs Slurm's client commands (Debian: slurm-client; on a "
            "cluster, its module); or use --executor local");
  return c;
}

/// One submitted job array.
struct Array {
  std::string id, tag;
  std::vector<std::size_t> jobs;  // indices into plan.jobs, by task index
};

/// tasks-TAG.json: what each task of an array runs (compare-task reads it).
fs::path write_tasks(const Plan& plan, const Array& a, const fs::path& exe, const fs::path& sdir) {
  nlohmann::ordered_json tasks;
  tasks["comparison"] = fs::absolute(plan.dir).string();
  tasks["jobs"] = nlohmann::json::array();
  for (std::size_t i : a.jobs) {
    const Job& j = plan.jobs[i];
    Job abs = j;
    abs.dir = fs::absolute(j.dir);
    tasks["jobs"].push_back({{"variant", plan.variants[j.variant].name},
                             {"seed", j.seed},
                             {"dir", abs.dir.string()},
                             {"argv", run_argv(exe, plan, abs)}});
  }
  const fs::path tasks_file = sdir / ("tasks-" + a.tag + ".json");
  std::ofstream(tasks_file) << tasks.dump(2) << "\n";
  return tasks_file;
}

/// array-TAG.sh: the batch script of an array, one run per task.
fs::path write_array_script(const CompareOptions& opts, const Plan& plan, const Array& a,
                            const fs::path& exe, const fs::path& tasks_file, const fs::path& sdir) {
  std::ostringstream script;
  script << "#!/bin/sh\n"
         << "# amflow compare: " << a.jobs.size() << " runs of " << plan.name
         << ", one per array task (" << tasks_file.filename().string() << ")\n"
         << "#SBATCH --job-name=" << sh_quote("amflow-" + plan.name) << "\n"
         << "#SBATCH --array=0-" << a.jobs.size() - 1
         << (opts.exec.array_limit > 0 ? "%" + std::to_string(opts.exec.array_limit) : "") << "\n"
         << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n"
         << "#SBATCH --output=" << (sdir / (a.tag + "-%a.out")).string() << "\n";
  if (opts.exec.timeout_s > 0)
    script << "#SBATCH --time=" << static_cast<long>(std::ceil(opts.exec.timeout_s / 60.0)) << "\n";
  if (!opts.exec.partition.empty()) script << "#SBATCH --partition=" << opts.exec.partition << "\n";
  const fs::path runner = opts.exec.task_exe.empty() ? exe : fs::absolute(opts.exec.task_exe);
  script << "exec " << sh_quote(runner.string()) << " compare-task "
         << sh_quote(tasks_file.string()) << " \"$SLURM_ARRAY_TASK_ID\"\n";
  const fs::path script_file = sdir / ("array-" + a.tag + ".sh");
  std::ofstream(script_file) << script.str();
  fs::permissions(script_file,
                  fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  return script_file;
}

/// Submits one array of `a.jobs` with sbatch and sets its id. On refusal,
/// cancels the arrays submitted before it and throws ConfigurationError.
void submit_array(const CompareOptions& opts, const Plan& plan, const SlurmCommands& slurm,
                  const fs::path& sdir, const std::vector<Array>& before, Array& a) {
  const fs::path exe = fs::absolute(opts.exe);
  const fs::path tasks_file = write_tasks(plan, a, exe, sdir);
  const fs::path script_file = write_array_script(opts, plan, a, exe, tasks_file, sdir);
  std::vector<std::string> argv = {slurm.sbatch.string(), "--parsable"};
  argv.insert(argv.end(), opts.exec.sbatch_args.begin(), opts.exec.sbatch_args.end());
  argv.push_back(script_file.string());
  const auto c = capture(argv);
  const std::string out = trim(c.out);
  if (c.status != 0 || out.empty() || !std::isdigit(static_cast<unsigned char>(out[0]))) {
    for (const auto& prev : before) capture({slurm.scancel.string(), prev.id});
    throw ConfigurationError(
        cli_loc(script_file.string()), "",
        "sbatch refused the job array (exit status " + std::to_string(c.status) + "): " + out);
  }
  a.id = out.substr(0, out.find(';'));  // "ID" or "ID;cluster"
  std::ofstream(sdir / ("array-" + a.tag + ".id")) << a.id << "\n";
  if (opts.progress)
    std::fprintf(stderr, "submitted %zu runs as Slurm job array %s (%s)\n", a.jobs.size(),
                 a.id.c_str(), script_file.c_str());
}

/// Follows the queue until no task of the arrays is in it. Returns false
/// (the arrays cancelled) if interrupted.
bool follow_queue(const CompareOptions& opts, const Plan& plan, const SlurmCommands& slurm,
                  const std::vector<Array>& arrays, std::size_t runs) {
  const bool tty = opts.progress && isatty(STDERR_FILENO);
  std::size_t last_done = static_cast<std::size_t>(-1);
  int queue_errors = 0;
  for (;;) {
    nap(opts.exec.poll_s);
    if (g_interrupted) {
      for (const auto& a : arrays) capture({slurm.scancel.string(), a.id});
      if (tty) std::fprintf(stderr, "\n");
      std::fprintf(stderr, "cancelled the Slurm job arrays");
      for (const auto& a : arrays) std::fprintf(stderr, " %s", a.id.c_str());
      std::fprintf(stderr, "\n");
      return false;
    }
    std::string ids;
    for (const auto& a : arrays) ids += (ids.empty() ? "" : ",") + a.id;
    const auto q = capture({slurm.squeue.string(), "-h", "-j", ids, "-o", "%i %T"});
    if (q.status != 0) {
      // A controller restarting, or the jobs aged out of its memory: the
      // status files say which runs ended; give up after a minute of errors.
      if (++queue_errors * opts.exec.poll_s > 60) {
        std::fprintf(stderr, "warning: squeue keeps failing (%s); collecting what ended\n",
                     trim(q.out).c_str());
        break;
      }
      continue;
    }
    queue_errors = 0;
    std::size_t done = 0;
    for (const auto& a : arrays)
      for (std::size_t i : a.jobs) done += fs::exists(status_file(plan.jobs[i]));
    if (opts.progress && done != last_done) {
      std::fprintf(stderr, "%s  Slurm: %zu of %zu runs ended%s", tty ? "\r" : "", done, runs,
                   tty ? "" : "\n");
      std::fflush(stderr);
      last_done = done;
    }
    if (trim(q.out).empty()) break;
  }
  if (tty) std::fprintf(stderr, "\n");
  return true;
}

/// A task without a status gets Slurm's verdict as its status.
void collect_verdicts(Plan& plan, const SlurmCommands& slurm, const std::vector<Array>& arrays,
                      const fs::path& sdir) {
  for (const auto& a : arrays)
    for (std::size_t t = 0; t < a.jobs.size(); ++t) {
      Job& j = plan.jobs[a.jobs[t]];
      if (read_status(j)) continue;
      const std::string task = a.id + "_" + std::to_string(t);
      const Verdict v = task_verdict(slurm.scontrol, task);
      RunStatus s;
      s.executor = "slurm";
      s.exit_status = v.signal ? 128 + v.signal : v.exit_code;
      s.timed_out = v.state == "TIMEOUT";
      s.lost = "Slurm task " + task + " ended " + v.state + " without a status";
      s.extra["slurm_job"] = task;
      const fs::path log = sdir / (a.tag + "-" + std::to_string(t) + ".out");
      s.extra["slurm_output"] = log.string();
      fs::create_directories(j.dir);
      if (!fs::exists(output_file(j)) && fs::exists(log)) fs::copy_file(log, output_file(j));
      write_status(status_file(j), s);
      read_status(j);
    }
}

}  // namespace

bool execute_slurm(const CompareOptions& opts, Plan& plan, const std::vector<std::size_t>& todo) {
  const SlurmCommands slurm = find_slurm();
  const fs::path sdir = fs::absolute(plan.dir) / "slurm";
  fs::create_directories(sdir);
  int batch = 0;
  while (fs::exists(sdir / ("tasks-" + std::to_string(batch) + ".json"))) ++batch;
  // Submit: one array per kMaxArray runs.
  std::vector<Array> arrays;
  for (std::size_t first = 0; first < todo.size(); first += kMaxArray, ++batch) {
    Array a;
    a.jobs.assign(todo.begin() + static_cast<long>(first),
                  todo.begin() + static_cast<long>(std::min(todo.size(), first + kMaxArray)));
    a.tag = std::to_string(batch);
    submit_array(opts, plan, slurm, sdir, arrays, a);
    arrays.push_back(std::move(a));
  }
  if (!follow_queue(opts, plan, slurm, arrays, todo.size())) return false;
  collect_verdicts(plan, slurm, arrays, sdir);
  return true;
}

}  // namespace amflow::cmp
