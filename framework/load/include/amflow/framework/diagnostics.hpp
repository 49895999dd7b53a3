#pragma once
/// @file
/// Located errors: every configuration error names the file, line, column,
/// key path, what was expected and what is valid.

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace amflow {

/// A place in an input: a YAML file position, or a command-line argument.
struct Loc {
  std::shared_ptr<const std::string> file;  ///< path, or "--set" style origin
  int line = 0;                             ///< 1-based; 0 if unknown
  int column = 0;                           ///< 1-based; 0 if unknown
  /// "file:line:column" (or "file" when no line is known).
  std::string str() const;
  bool known() const { return file != nullptr; }
};

/// One error.
struct Diagnostic {
  Loc loc;
  std::string key_path;  ///< e.g. "nodes.controller.params.horizon"; may be empty
  std::string message;
  /// "file:line:col: error: key.path: message"
  std::string str() const;
};

/// A configuration error with one or more diagnostics (validation collects
/// as many as it can before giving up). The CLI prints them and exits with 2.
class ConfigurationError : public std::runtime_error {
 public:
  explicit ConfigurationError(std::vector<Diagnostic> d);
  ConfigurationError(Loc loc, std::string key_path, std::string message)
      : ConfigurationError(
            std::vector<Diagnostic>{{std::move(loc), std::move(key_path), std::move(message)}}) {}
  const std::vector<Diagnostic>& diagnostics() const { return diags_; }

 private:
  std::vector<Diagnostic> diags_;
};

/// Sorted for reading: by file, line and column (command-line origins such
/// as "--set ..." after the files), duplicates removed.
std::vector<Diagnostic> sorted_diagnostics(std::vector<Diagnostic> d);

/// Levenshtein distance (for "did you mean").
std::size_t edit_distance(std::string_view a, std::string_view b);

/// "; did you mean 'x'?" for the closest candidate within a sensible
/// distance, or "" if none is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

/// "a, b, c" (sorted as given).
std::string join(const std::vector<std::string>& items, std::string_view sep = ", ");

/// Shortest text that reads back as the same double, visibly a float ("2.0",
/// not "2"), for messages and for YAML written back (pipeline.yaml).
std::string fmt_double(double v);

namespace detail {
/// Runs `f`; a ConfigurationError it throws adds its diagnostics to `diags`
/// instead of stopping (returns false then), so that every phase collects.
template <class F>
bool collect(std::vector<Diagnostic>& diags, F&& f) {
  try {
    f();
    return true;
  } catch (const ConfigurationError& e) {
    diags.insert(diags.end(), e.diagnostics().begin(), e.diagnostics().end());
    return false;
  }
}
}  // namespace detail

}  // namespace amflow
