#pragma once
// A writer child process (the episode video's, the bag's): spawned with
// posix_spawn, its stdin a Unix socket that amflow streams records into
// (send() with MSG_NOSIGNAL: a writer that died is an error, not a SIGPIPE),
// its stdout a pipe for its JSON replies.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace amflow::detail {

/// <exe>/../lib/amflow/`name`, in the build tree as installed, or the
/// environment variable `env` when it is set (tests).
inline std::filesystem::path writer_exe(const char* env, const char* name) {
  if (const char* e = std::getenv(env); e && *e) return e;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return exe.parent_path().parent_path() / "lib" / "amflow" / name;
}

/// The status of a child process in words: "exit status 1", "signal 9".
inline std::string child_status(int st) {
  return WIFSIGNALED(st) ? "signal " + std::to_string(WTERMSIG(st))
                         : "exit status " + std::to_string(WEXITSTATUS(st));
}

struct WriterProcess {
  pid_t pid = -1;
  int in = -1, out = -1;

  /// Starts `exe` with `args`. An absent executable is the error "`what`
  /// EXE is not there (`missing_hint`)".
  void start(const std::filesystem::path& exe, const std::vector<std::string>& args,
             const std::string& what, const std::string& missing_hint) {
    if (!std::filesystem::exists(exe))
      throw std::runtime_error(what + " " + exe.string() + " is not there (" + missing_hint + ")");
    int sv[2], po[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
      throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
    if (pipe2(po, O_CLOEXEC) != 0) {
      close(sv[0]);
      close(sv[1]);
      throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, sv[1], 0);
    posix_spawn_file_actions_adddup2(&fa, po[1], 1);
    std::vector<std::string> a = {exe.string()};
    a.insert(a.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(sv[1]);
    close(po[1]);
    in = sv[0];
    out = po[0];
    if (rc != 0) {
      pid = -1;
      throw std::runtime_error("cannot start " + exe.string() + ": " + std::strerror(rc));
    }
  }
  bool send_all(const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    while (n) {
      const ssize_t k = ::send(in, c, n, MSG_NOSIGNAL);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) return false;
      c += k;
      n -= static_cast<std::size_t>(k);
    }
    return true;
  }
  /// One line of the writer's stdout (without its newline), waiting at most
  /// `timeout_ms`; false at EOF or on the timeout (`*timed_out` says which).
  bool read_line(int timeout_ms, std::string* line, bool* timed_out) {
    line->clear();
    *timed_out = false;
    for (;;) {
      pollfd p{out, POLLIN, 0};
      const int r = poll(&p, 1, timeout_ms);
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) {
        *timed_out = true;
        return false;
      }
      char c;
      const ssize_t k = ::read(out, &c, 1);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) return false;
      if (c == '\n') return true;
      line->push_back(c);
    }
  }
  void close_input() {
    if (in >= 0) close(in);
    in = -1;
  }
  /// Closes its input, then returns the rest of its stdout and its exit status.
  std::string wait(int* status) {
    close_input();
    std::string s;
    char buf[4096];
    for (ssize_t k; out >= 0 && (k = read(out, buf, sizeof buf)) != 0;) {
      if (k < 0) {
        if (errno == EINTR) continue;
        break;
      }
      s.append(buf, static_cast<std::size_t>(k));
    }
    if (out >= 0) close(out);
    out = -1;
    int st = 0;
    while (pid > 0 && waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    pid = -1;
    *status = st;
    return s;
  }
  /// Kills a writer still running and reaps it.
  void abort() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      int st;
      wait(&st);
    }
    close_input();
    if (out >= 0) close(out);
    out = -1;
  }
  ~WriterProcess() { abort(); }
};

}  // namespace amflow::detail
