#include "capture_process.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "capture_protocol.hpp"

extern char** environ;

namespace amflow::camera {

CaptureProcess::CaptureProcess(const std::string& executable, const SourceOptions& o) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  std::ostringstream fps;
  fps.precision(17);
  fps << o.capture_fps;
  std::vector<std::string> args = {executable,
                                   o.source,
                                   std::to_string(o.width),
                                   std::to_string(o.height),
                                   o.crop == Crop::none ? "none" : "center",
                                   std::to_string(o.capture_width),
                                   std::to_string(o.capture_height),
                                   fps.str(),
                                   o.fourcc.empty() ? "-" : o.fourcc};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 0);
  posix_spawn_file_actions_adddup2(&fa, sv[1], 1);
  const int rc = ::posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(sv[1]);
  fd_ = sv[0];
  if (rc != 0) {
    ::close(fd_);
    fd_ = -1;
    pid_ = -1;
    throw std::runtime_error("cannot start the capture process " + executable + ": " +
                             std::strerror(rc));
  }
  std::uint8_t ok = 0;
  if (!get(ok)) {
    shutdown();
    throw std::runtime_error("the capture process " + executable +
                             " ended before answering (see its messages above)");
  }
  if (!ok) {
    std::string option, message;
    const bool read = get_str(option) && get_str(message);
    shutdown();
    if (!read) throw std::runtime_error("the capture process " + executable + " failed");
    throw SourceError(option, message);
  }
  std::uint8_t file = 0;
  std::int32_t w = 0, h = 0;
  std::int64_t count = 0;
  if (!(get(file) && get(w) && get(h) && get(fps_) && get(count) && get_str(backend_) &&
        get_str(fourcc_) && get_str(description_))) {
    shutdown();
    throw std::runtime_error("the capture process " + executable + " ended mid-answer");
  }
  is_file_ = file != 0;
  native_w_ = w;
  native_h_ = h;
}

CaptureProcess::~CaptureProcess() {
  shutdown();
  if (fd_ >= 0) ::close(fd_);
}

void CaptureProcess::shutdown() {
  if (fd_ >= 0) ::shutdown(fd_, SHUT_RDWR);  // a read() blocked in another thread returns
  if (pid_ > 0) {
    // The process exits on the closed socket; a camera read that blocks it ends with the signal.
    ::kill(pid_, SIGTERM);
    int st = 0;
    while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
}

bool CaptureProcess::recv_all(void* p, std::size_t n) {
  auto* c = static_cast<char*>(p);
  while (n > 0) {
    const ssize_t k = ::recv(fd_, c, n, 0);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    c += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}

bool CaptureProcess::get_str(std::string& s) {
  std::uint32_t n = 0;
  if (!get(n) || n > (1u << 20)) return false;
  s.resize(n);
  return recv_all(s.data(), n);
}

bool CaptureProcess::send_byte(char c) {
  for (;;) {
    const ssize_t k = ::send(fd_, &c, 1, MSG_NOSIGNAL);
    if (k < 0 && errno == EINTR) continue;
    return k == 1;
  }
}

bool CaptureProcess::read(Frame& out) {
  std::uint8_t ok = 0;
  if (fd_ < 0 || !send_byte(protocol::kNext) || !get(ok) || !ok) return false;
  std::int64_t index = 0;
  std::uint32_t n = 0;
  if (!(get(out.pts) && get(index) && get(n)) || n > (1u << 28)) return false;
  out.index = index;
  out.rgb.resize(n);
  return recv_all(out.rgb.data(), n);
}

bool CaptureProcess::rewind() {
  std::uint8_t ok = 0;
  return fd_ >= 0 && send_byte(protocol::kRewind) && get(ok) && ok;
}

}  // namespace amflow::camera
