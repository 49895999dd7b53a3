#include "amflow/framework/stats.hpp"

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace amflow::stats {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double sf_normal(double z) {
  return boost::math::cdf(boost::math::complement(boost::math::normal_distribution<>(), z));
}

}  // namespace

double student_t_cdf(double t, double dof) {
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  return boost::math::cdf(boost::math::students_t_distribution<>(dof), t);
}

double student_t_quantile(double p, double dof) {
  if (p <= 0) return -std::numeric_limits<double>::infinity();
  if (p >= 1) return std::numeric_limits<double>::infinity();
  return boost::math::quantile(boost::math::students_t_distribution<>(dof), p);
}

double normal_quantile(double p) {
  if (p <= 0) return -std::numeric_limits<double>::infinity();
  if (p >= 1) return std::numeric_limits<double>::infinity();
  return boost::math::quantile(boost::math::normal_distribution<>(), p);
}

Summary summarize(const std::vector<double>& x) {
  Summary s;
  double sum = 0;
  s.min = std::numeric_limits<double>::infinity();
  s.max = -std::numeric_limits<double>::infinity();
  for (double v : x) {
    if (!std::isfinite(v)) continue;
    ++s.n;
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  if (s.n == 0) {
    s.mean = s.std = s.ci_low = s.ci_high = s.min = s.max = kNaN;
    return s;
  }
  s.mean = sum / static_cast<double>(s.n);
  double ss = 0;
  for (double v : x)
    if (std::isfinite(v)) ss += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(ss / static_cast<double>(s.n - 1)) : 0.0;
  s.ci_low = s.ci_high = s.mean;
  if (s.n > 1 && s.std > 0) {
    const double h = student_t_quantile(0.975, static_cast<double>(s.n - 1)) * s.std /
                     std::sqrt(static_cast<double>(s.n));
    s.ci_low = s.mean - h;
    s.ci_high = s.mean + h;
  }
  return s;
}

std::vector<double> paired_differences(const std::vector<double>& a,
                                       const std::vector<double>& b) {
  std::vector<double> d;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) d.push_back(b[i] - a[i]);
  return d;
}

bool is_binary(const std::vector<double>& x) {
  bool any = false;
  for (double v : x) {
    if (!std::isfinite(v)) continue;
    if (v != 0.0 && v != 1.0) return false;
    any = true;
  }
  return any;
}

bool is_constant(const std::vector<double>& d) {
  if (d.empty()) return true;
  const auto [lo, hi] = std::minmax_element(d.begin(), d.end());
  const double scale = std::max({1e-300, std::abs(*lo), std::abs(*hi)});
  return *hi - *lo <= 1e-12 * scale;
}

PairedTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b) {
  PairedTest r;
  const auto d = paired_differences(a, b);
  r.n = d.size();
  r.diff = summarize(d);
  r.t = r.p_value = kNaN;
  if (r.n < 2 || is_constant(d) || !(r.diff.std > 0)) return r;
  r.dof = static_cast<double>(r.n - 1);
  const double se = r.diff.std / std::sqrt(static_cast<double>(r.n));
  r.t = r.diff.mean / se;
  r.p_value = 2.0 * boost::math::cdf(boost::math::complement(
                        boost::math::students_t_distribution<>(r.dof), std::abs(r.t)));
  r.p_value = std::min(1.0, r.p_value);
  return r;
}

Wilcoxon wilcoxon_signed_rank(const std::vector<double>& a, const std::vector<double>& b) {
  Wilcoxon w;
  w.z = w.p_value = kNaN;
  std::vector<double> d;
  for (double x : paired_differences(a, b)) {
    if (x == 0.0)
      ++w.zeros;
    else
      d.push_back(x);
  }
  const std::size_t n = d.size();
  w.n = n;
  if (n == 0) return w;
  // Average ranks of |d|; each group of t tied values adds t^3 - t to the
  // tie correction of the variance.
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(),
            [&](std::size_t i, std::size_t j) { return std::abs(d[i]) < std::abs(d[j]); });
  std::vector<double> rank(n);
  double tie_sum = 0;
  bool ties = false;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && std::abs(d[idx[j]]) == std::abs(d[idx[i]])) ++j;
    const double avg = 0.5 * static_cast<double>(i + 1 + j);  // mean of ranks i+1 .. j
    for (std::size_t k = i; k < j; ++k) rank[idx[k]] = avg;
    const double t = static_cast<double>(j - i);
    if (j - i > 1) ties = true;
    tie_sum += t * t * t - t;
    i = j;
  }
  for (std::size_t i = 0; i < n; ++i) (d[i] > 0 ? w.w_plus : w.w_minus) += rank[i];
  w.statistic = std::min(w.w_plus, w.w_minus);
  const double nn = static_cast<double>(n);
  w.exact = n <= 50 && !ties && w.zeros == 0;
  if (w.exact) {
    // Null distribution of W+: each rank 1..n is positive with probability
    // 1/2, so count the subsets of {1..n} by their sum (exact in doubles
    // for n <= 50: the counts stay below 2^53).
    const std::size_t total = n * (n + 1) / 2;
    std::vector<double> count(total + 1, 0.0);
    count[0] = 1;
    for (std::size_t r = 1; r <= n; ++r)
      for (std::size_t s = total; s >= r; --s) count[s] += count[s - r];
    const double all = std::ldexp(1.0, static_cast<int>(n));
    const auto wp = static_cast<std::size_t>(std::llround(w.w_plus));
    double le = 0, ge = 0;
    for (std::size_t s = 0; s <= total; ++s) {
      if (s <= wp) le += count[s];
      if (s >= wp) ge += count[s];
    }
    w.p_value = std::min(1.0, 2.0 * std::min(le, ge) / all);
    return w;
  }
  const double mean = nn * (nn + 1) / 4;
  const double var = (nn * (nn + 1) * (2 * nn + 1) - tie_sum / 2) / 24;
  if (!(var > 0)) return w;
  const double diff = w.statistic - mean;
  const double cc = diff > 0 ? 0.5 : diff < 0 ? -0.5 : 0.0;  // continuity correction
  w.z = (diff - cc) / std::sqrt(var);
  w.p_value = std::min(1.0, 2.0 * sf_normal(std::abs(w.z)));
  return w;
}

double mcnemar_exact_p(std::size_t b, std::size_t c) {
  const std::size_t m = b + c;
  if (m == 0) return 1.0;
  const boost::math::binomial_distribution<> bin(static_cast<double>(m), 0.5);
  return std::min(1.0, 2.0 * boost::math::cdf(bin, static_cast<double>(std::min(b, c))));
}

McNemar mcnemar_exact(const std::vector<double>& a, const std::vector<double>& b) {
  McNemar r;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    ++r.n;
    if (a[i] == 1.0 && b[i] == 0.0) ++r.b;
    if (a[i] == 0.0 && b[i] == 1.0) ++r.c;
  }
  r.p_value = mcnemar_exact_p(r.b, r.c);
  return r;
}

Interval bootstrap_mean_ci(const std::vector<double>& d, std::uint64_t seed,
                           std::size_t resamples, double level) {
  std::vector<double> x;
  for (double v : d)
    if (std::isfinite(v)) x.push_back(v);
  if (x.empty() || resamples == 0) return {kNaN, kNaN};
  const std::uint64_t n = x.size();
  std::mt19937_64 rng(seed);
  // Unbiased index in [0, n): reject the top partial block of 2^64 values.
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              std::numeric_limits<std::uint64_t>::max() % n;
  auto draw = [&] {
    std::uint64_t r;
    do r = rng();
    while (r >= limit);
    return static_cast<std::size_t>(r % n);
  };
  std::vector<double> means(resamples);
  for (auto& m : means) {
    double s = 0;
    for (std::uint64_t i = 0; i < n; ++i) s += x[draw()];
    m = s / static_cast<double>(n);
  }
  std::sort(means.begin(), means.end());
  auto quantile = [&](double q) {
    const double h = q * static_cast<double>(resamples - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, resamples - 1);
    return means[lo] + (h - static_cast<double>(lo)) * (means[hi] - means[lo]);
  };
  return {quantile((1 - level) / 2), quantile((1 + level) / 2)};
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  std::vector<double> out(p.size(), kNaN);
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::isfinite(p[i])) idx.push_back(i);
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t i, std::size_t j) { return p[i] < p[j]; });
  const double m = static_cast<double>(idx.size());
  double running = 0;  // adjusted p-values are kept monotone
  for (std::size_t k = 0; k < idx.size(); ++k) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(k)) * p[idx[k]]));
    out[idx[k]] = running;
  }
  return out;
}

double seeds_for_power_paired_t(double mean_d, double sd_d, double alpha, double power) {
  if (!std::isfinite(mean_d) || !std::isfinite(sd_d) || mean_d == 0 || !(sd_d > 0)) return kNaN;
  const double za = normal_quantile(1 - alpha / 2), zb = normal_quantile(power);
  const double e = (za + zb) * sd_d / mean_d;
  return std::ceil(e * e + za * za / 2);
}

double seeds_for_power_mcnemar(double p10, double p01, double alpha, double power) {
  const double psi = p10 + p01, delta = p01 - p10;
  if (!std::isfinite(psi) || delta == 0 || !(psi > 0)) return kNaN;
  const double za = normal_quantile(1 - alpha / 2), zb = normal_quantile(power);
  const double num = za * std::sqrt(psi) + zb * std::sqrt(std::max(0.0, psi - delta * delta));
  return std::ceil(num * num / (delta * delta));
}

void wilson_interval(std::size_t k, std::size_t n, double* low, double* high) {
  if (n == 0) {
    *low = 0;
    *high = 1;
    return;
  }
  const double z = 1.959963984540054, nn = static_cast<double>(n), p = static_cast<double>(k) / nn;
  const double den = 1 + z * z / nn;
  const double centre = (p + z * z / (2 * nn)) / den;
  const double half = z * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn)) / den;
  *low = k == 0 ? 0.0 : std::max(0.0, centre - half);  // exact ends, not rounding residue
  *high = k == n ? 1.0 : std::min(1.0, centre + half);
}

}  // namespace amflow::stats
