#pragma once
// What the ros_bridge tests share: running a command (its exit status, -1
// if it did not exit, and its stdout and stderr together) and a temporary
// folder per test binary for the runs' outputs, removed at exit.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

namespace amflow::ros_bridge::test {

struct Result {
  int rc = -1;
  std::string output;
};

inline Result sh(const std::string& cmd) {
  Result r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.output += buf.data();
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// <temp>/<prefix><pid>: one per test binary (a static object), removed
/// with everything in it when the binary exits.
class TempRoot {
 public:
  explicit TempRoot(const std::string& prefix)
      : path_(std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()))) {}
  ~TempRoot() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempRoot(const TempRoot&) = delete;
  TempRoot& operator=(const TempRoot&) = delete;
  const std::filesystem::path& path() const { return path_; }
  /// path()/name, emptied, its parent created.
  std::filesystem::path fresh(const std::string& name) const {
    const std::filesystem::path d = path_ / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d.parent_path());
    return d;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace amflow::ros_bridge::test
