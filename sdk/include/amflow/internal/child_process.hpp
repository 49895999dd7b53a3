#pragma once
/// @file
/// Shipped but private (not part of the plugin API): running a risky
/// function in a forked child process, for readers that hand untrusted files
/// to libraries that crash or loop on corrupt input (libhdf5, PCL). Linux
/// only.

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#if defined(__SANITIZE_ADDRESS__)
#define AMFLOW_INTERNAL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AMFLOW_INTERNAL_ASAN 1
#endif
#endif
#ifdef AMFLOW_INTERNAL_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace amflow::internal {

/// What became of a child of run_in_child().
struct ChildOutcome {
  bool started = false;    ///< pipe and fork succeeded
  int start_errno = 0;     ///< errno of the pipe or fork that failed
  bool timed_out = false;  ///< it ran past the timeout and was killed
  int status = 0;          ///< waitpid's status (WIFEXITED, WIFSIGNALED, ...)
  std::string output;      ///< what it wrote on its descriptor
};

/// Writes all of `n` bytes to `fd` (retrying short writes); false on error.
inline bool write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

/// Runs `body(fd)` in a forked child and returns its exit status as the
/// child's (through _exit: no atexit handlers, no flush of the parent's
/// buffers). The child dies with its parent (PR_SET_PDEATHSIG): a reader
/// whose caller was killed, or a fuzzer that gave up, leaves no process
/// holding a core. The parent collects what the child writes on `fd` until
/// the child closes it (ends) or `timeout` passes; then the child is killed.
/// Under AddressSanitizer (the fuzz build) a sanitizer report ends the
/// child only. Never throws; a failed pipe or fork is `started == false`.
template <typename Body>
ChildOutcome run_in_child(Body&& body, std::chrono::milliseconds timeout) {
  ChildOutcome r;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    r.start_errno = errno;
    return r;
  }
  std::fflush(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    r.start_errno = errno;
    close(fds[0]);
    close(fds[1]);
    return r;
  }
  if (pid == 0) {
    close(fds[0]);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(5);
#ifdef AMFLOW_INTERNAL_ASAN
    // libFuzzer's death callback would save the input as the fuzzer's crash.
    __sanitizer_set_death_callback(nullptr);
#endif
    int status = 4;
    try {
      status = body(fds[1]);
    } catch (...) {
    }
    _exit(status);
  }
  r.started = true;
  close(fds[1]);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  char buf[1 << 16];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      r.timed_out = true;
      break;
    }
    pollfd pf{fds[0], POLLIN, 0};
    const int n = poll(&pf, 1, static_cast<int>(left));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      r.timed_out = n == 0;
      break;
    }
    const ssize_t got = read(fds[0], buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // the child closed the pipe: it has ended
    r.output.append(buf, static_cast<std::size_t>(got));
  }
  close(fds[0]);
  if (r.timed_out) kill(pid, SIGKILL);
  while (waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  return r;
}

/// "11 (Segmentation fault)".
inline std::string signal_text(int sig) {
  const char* d = strsignal(sig);
  return std::to_string(sig) + " (" + (d ? d : "unknown") + ")";
}

}  // namespace amflow::internal
