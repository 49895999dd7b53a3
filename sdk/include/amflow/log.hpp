#pragma once
/// @file
/// Logging for nodes. The engine owns the sinks (terminal, the run's log file).

#include <sstream>
#include <string>
#include <string_view>

namespace amflow {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Where a node's log lines go. Implemented by the engine; each line is
/// prefixed with the time and the node's name.
/// @note Formatting allocates: do not log on every step of a controller.
class Logger {
 public:
  virtual ~Logger() = default;
  /// Writes one line at the given level.
  virtual void write(LogLevel level, std::string_view text) = 0;
  /// Lines below this level are dropped before formatting.
  virtual LogLevel level() const = 0;

  /// Concatenates the arguments with operator<< and writes them.
  template <class... A>
  void debug(const A&... a) {
    emit(LogLevel::kDebug, a...);
  }
  template <class... A>
  void info(const A&... a) {
    emit(LogLevel::kInfo, a...);
  }
  template <class... A>
  void warn(const A&... a) {
    emit(LogLevel::kWarn, a...);
  }
  template <class... A>
  void error(const A&... a) {
    emit(LogLevel::kError, a...);
  }

 private:
  template <class... A>
  void emit(LogLevel l, const A&... a) {
    if (l < level()) return;
    std::ostringstream os;
    (os << ... << a);
    write(l, os.str());
  }
};

}  // namespace amflow
