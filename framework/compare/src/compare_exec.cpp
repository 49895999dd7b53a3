// `amflow compare`, executing on this machine: starting a run, the pool of
// parallel runs with its per-run time limit, the runs' status files, and
// the body of a Slurm array task.
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <thread>

#include "compare_internal.hpp"

namespace amflow::cmp {

std::atomic<bool> g_interrupted{false};

void write_status(const fs::path& file, const RunStatus& s) {
  nlohmann::ordered_json j;
  j["exit_status"] = s.exit_status;
  j["timed_out"] = s.timed_out;
  j["seconds"] = s.seconds;
  j["executor"] = s.executor;
  if (!s.lost.empty()) j["lost"] = s.lost;
  for (auto it = s.extra.begin(); it != s.extra.end(); ++it) j[it.key()] = it.value();
  const fs::path tmp = file.parent_path() / ".status.json.tmp";
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, file);
}

bool read_status(Job& j) {
  std::ifstream f(status_file(j));
  if (!f) return false;
  try {
    const auto s = nlohmann::json::parse(f);
    j.status = s.at("exit_status").get<int>();
    j.timed_out = s.value("timed_out", false);
    j.lost = s.value("lost", std::string());
    j.has_status = true;
    return true;
  } catch (const nlohmann::json::exception&) {
    return false;  // unreadable: as if the run never reported; it runs again
  }
}

pid_t spawn_run(const std::vector<std::string>& argv, const fs::path& output) {
  fs::create_directories(output.parent_path());
  // Everything the child needs is made before fork: after it, only
  // async-signal-safe calls until exec.
  std::vector<std::string> args = argv;
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const std::string out = output.string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    setpgid(0, 0);                     // its own group: a terminal's Ctrl-C reaches us only
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed comparison leaves no run behind
    if (getppid() != parent) _exit(127);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    for (int s : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) sigaction(s, &dfl, nullptr);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    const int fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = open("/dev/null", O_RDONLY);
    if (fd < 0 || in < 0) _exit(127);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    dup2(in, STDIN_FILENO);
    execv(cargv[0], cargv.data());
    const char msg[] = "amflow compare: cannot execute the run\n";
    if (write(STDERR_FILENO, msg, sizeof msg - 1) < 0) _exit(127);
    _exit(127);
  }
  setpgid(pid, pid);  // also here: no race with a signal sent right away
  return pid;
}

namespace {

int exit_status_of(int st) {
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return -1;
}

using Clock = std::chrono::steady_clock;

struct Running {
  std::size_t job;
  Clock::time_point started;
  bool term_sent = false;  ///< over its time: SIGTERM sent, SIGKILL follows
  Clock::time_point term_at;
};

constexpr auto kGrace = std::chrono::seconds(5);  ///< SIGTERM to SIGKILL

/// Stops every running run (TERM, then KILL after the grace) and reaps them.
void stop_all(std::map<pid_t, Running>& running) {
  for (auto& [pid, r] : running) kill(-pid, SIGTERM);
  const auto until = Clock::now() + kGrace;
  while (!running.empty()) {
    int st = 0;
    const pid_t pid = waitpid(-1, &st, WNOHANG);
    if (pid > 0) {
      running.erase(pid);
      continue;
    }
    if (pid < 0 && errno == ECHILD) break;
    if (Clock::now() > until)
      for (auto& [p, r] : running) kill(-p, SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

bool execute_local(const CompareOptions& opts, Plan& plan, const std::vector<std::size_t>& todo) {
  const bool tty = opts.progress && isatty(STDERR_FILENO);
  const int jobs_max = std::max(1, opts.exec.jobs);
  const double limit = opts.exec.timeout_s;
  std::map<pid_t, Running> running;
  std::size_t next = 0, done = 0;
  while (done < todo.size()) {
    if (g_interrupted) {
      stop_all(running);
      if (tty) std::fprintf(stderr, "\n");
      return false;
    }
    while (next < todo.size() && static_cast<int>(running.size()) < jobs_max) {
      const std::size_t i = todo[next++];
      const Job& j = plan.jobs[i];
      fs::create_directories(j.dir);
      const pid_t pid = spawn_run(run_argv(opts.exe, plan, j), output_file(j));
      running[pid] = Running{i, Clock::now(), false, Clock::now()};
    }
    // Time limits: TERM at the limit, KILL after the grace.
    const auto now = Clock::now();
    for (auto& [pid, r] : running) {
      if (limit <= 0) break;
      if (!r.term_sent && now - r.started > std::chrono::duration<double>(limit)) {
        kill(-pid, SIGTERM);
        r.term_sent = true;
        r.term_at = now;
      } else if (r.term_sent && now - r.term_at > kGrace) {
        kill(-pid, SIGKILL);
      }
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (pid < 0) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    if (g_interrupted) {  // its status may be the interruption's: not recorded
      running.erase(it);
      continue;
    }
    Job& j = plan.jobs[it->second.job];
    RunStatus s;
    s.exit_status = exit_status_of(st);
    s.timed_out = it->second.term_sent;
    s.seconds = std::chrono::duration<double>(Clock::now() - it->second.started).count();
    s.executor = "local";
    running.erase(it);
    if (s.exit_status == 2 && !s.timed_out) {
      stop_all(running);
      throw ConfigurationError(cli_loc(output_file(j).string()), "",
                               "run of variant '" + plan.variants[j.variant].name +
                                   "' rejected its input; see that file");
    }
    if (s.timed_out) s.extra["timeout_s"] = limit;
    write_status(status_file(j), s);
    read_status(j);
    ++done;
    if (opts.progress) {
      const bool failed = j.status != 0 || !fs::exists(j.dir / "metrics.json");
      std::fprintf(stderr, "%s  [%3zu/%zu] %-9s %-12s seed %-6llu %6.1f s%s", tty ? "\r" : "", done,
                   todo.size(),
                   s.timed_out ? "TIMED OUT"
                   : failed    ? "FAILED"
                               : "ok",
                   plan.variants[j.variant].name.c_str(), static_cast<unsigned long long>(j.seed),
                   s.seconds, tty ? "" : "\n");
      if (failed && tty) std::fprintf(stderr, "\n    see %s\n", output_file(j).c_str());
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  return true;
}

}  // namespace amflow::cmp

namespace amflow {

int run_compare_task(const std::filesystem::path& tasks, std::size_t index) {
  using namespace cmp;
  std::ifstream f(tasks);
  if (!f) throw std::runtime_error("cannot read " + tasks.string());
  const auto t = nlohmann::json::parse(f);
  const auto& jobs = t.at("jobs");
  if (index >= jobs.size())
    throw std::runtime_error(tasks.string() + " has " + std::to_string(jobs.size()) +
                             " tasks; no task " + std::to_string(index));
  const auto& job = jobs.at(index);
  const fs::path dir = job.at("dir").get<std::string>();
  const auto argv = job.at("argv").get<std::vector<std::string>>();
  std::error_code ec;
  fs::remove_all(dir, ec);  // a requeued task starts clean
  fs::create_directories(dir);
  const auto t0 = std::chrono::steady_clock::now();
  // Slurm ends a task over its time limit with SIGTERM to every process of
  // it: the run stops and this task writes no status (the executor reads
  // Slurm's verdict instead).
  const pid_t pid = spawn_run(argv, dir / "output.txt");
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  RunStatus s;
  s.exit_status = exit_status_of(st);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.executor = "slurm";
  const char* jid = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* tid = std::getenv("SLURM_ARRAY_TASK_ID");
  if (jid && tid) s.extra["slurm_job"] = std::string(jid) + "_" + tid;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) s.extra["host"] = host;
  write_status(dir / "status.json", s);
  return s.exit_status;
}

}  // namespace amflow
