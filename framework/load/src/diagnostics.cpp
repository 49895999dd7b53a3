#include "amflow/framework/diagnostics.hpp"

#include <algorithm>
#include <numeric>
#include <sstream>
#include <tuple>

namespace amflow {

std::string Loc::str() const {
  if (!file) return "<unknown>";
  std::string s = *file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  return s;
}

std::string Diagnostic::str() const {
  std::string s = loc.str() + ": error: ";
  if (!key_path.empty()) s += key_path + ": ";
  return s + message;
}

namespace {
std::string summarise(const std::vector<Diagnostic>& d) {
  std::string s;
  for (const auto& x : d) {
    if (!s.empty()) s += "\n";
    s += x.str();
  }
  return s;
}
}  // namespace

ConfigurationError::ConfigurationError(std::vector<Diagnostic> d)
    : std::runtime_error(summarise(d)), diags_(std::move(d)) {}

std::vector<Diagnostic> sorted_diagnostics(std::vector<Diagnostic> d) {
  auto key = [](const Diagnostic& x) {
    const std::string f = x.loc.file ? *x.loc.file : std::string();
    const bool cmdline = f.empty() || f.rfind("--", 0) == 0;
    return std::make_tuple(cmdline, f, x.loc.line, x.loc.column);
  };
  std::stable_sort(d.begin(), d.end(),
                   [&](const Diagnostic& a, const Diagnostic& b) { return key(a) < key(b); });
  d.erase(std::unique(d.begin(), d.end(),
                      [&](const Diagnostic& a, const Diagnostic& b) {
                        return key(a) == key(b) && a.message == b.message &&
                               a.key_path == b.key_path;
                      }),
          d.end());
  return d;
}

// Optimal string alignment distance: Levenshtein plus adjacent
// transpositions, the commonest typo ("egdes" for "edges").
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::size_t> d((n + 1) * (m + 1));
  auto at = [&](std::size_t i, std::size_t j) -> std::size_t& { return d[i * (m + 1) + j]; };
  for (std::size_t i = 0; i <= n; ++i) at(i, 0) = i;
  for (std::size_t j = 0; j <= m; ++j) at(0, j) = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      at(i, j) = std::min({at(i - 1, j) + 1, at(i, j - 1) + 1, at(i - 1, j - 1) + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        at(i, j) = std::min(at(i, j), at(i - 2, j - 2) + 1);
    }
  }
  return at(n, m);
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    // A prefix ("output" for "out", "pos" for "position") is a likely slip too.
    const bool prefix =
        std::min(word.size(), c.size()) >= 2 && (c.rfind(word, 0) == 0 || word.rfind(c, 0) == 0);
    if (prefix) d = std::min<std::size_t>(d, 1);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  // Close enough to be a typo: at most a third of the word, and at least 1.
  const std::size_t limit = std::max<std::size_t>(2, (word.size() + 2) / 3);
  if (best.empty() || best_d > limit) return "";
  return "; did you mean '" + best + "'?";
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) s += sep;
    s += items[i];
  }
  return s;
}

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  // Keep it visibly a float in YAML ("2" would read back as an int).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace amflow
