// Prints amflow's statistics for the data sets on stdin, one JSON object a
// line, for tests/scripts/test_stats_scipy.py to compare with SciPy.
// Input, one data set a line: NAME A1,A2,... B1,B2,...  (paired values)
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "amflow/framework/stats.hpp"

namespace {

std::vector<double> parse(const std::string& csv) {
  std::vector<double> v;
  std::stringstream ss(csv);
  for (std::string x; std::getline(ss, x, ',');) v.push_back(std::stod(x));
  return v;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

int main() {
  using namespace amflow::stats;
  for (std::string line; std::getline(std::cin, line);) {
    std::istringstream in(line);
    std::string name, a_csv, b_csv;
    if (!(in >> name >> a_csv >> b_csv)) continue;
    const auto a = parse(a_csv), b = parse(b_csv);
    const auto t = paired_t_test(a, b);
    const auto w = wilcoxon_signed_rank(a, b);
    nlohmann::json j = {{"name", name},
                        {"t", num(t.t)},
                        {"t_p", num(t.p_value)},
                        {"w_statistic", w.statistic},
                        {"w_exact", w.exact},
                        {"w_z", num(w.z)},
                        {"w_p", num(w.p_value)},
                        {"power_t", num(seeds_for_power_paired_t(t.diff.mean, t.diff.std))}};
    if (is_binary(a) && is_binary(b)) {
      const auto m = mcnemar_exact(a, b);
      j["mcnemar_b"] = m.b;
      j["mcnemar_c"] = m.c;
      j["mcnemar_p"] = m.p_value;
    }
    std::cout << j.dump() << "\n";
  }
  return 0;
}
