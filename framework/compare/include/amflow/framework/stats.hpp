#pragma once
/// @file
/// Small-sample statistics for A/B comparisons on paired seeds: summaries
/// and intervals, the paired t-test, the Wilcoxon signed-rank test, the exact
/// McNemar test, a seeded percentile bootstrap, Holm's correction and the
/// number of seeds for 80% power. Distributions come from Boost.Math; the
/// tests themselves are written here from their definitions
/// (docs/controllers.md, "Statistics").

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace amflow::stats {

/// P(T <= t) for Student's t with `dof` degrees of freedom (dof > 0).
double student_t_cdf(double t, double dof);

/// The p-quantile of Student's t with `dof` degrees of freedom.
double student_t_quantile(double p, double dof);

/// The p-quantile of the standard normal distribution.
double normal_quantile(double p);

struct Summary {
  std::size_t n = 0;
  double mean = 0, std = 0;  ///< std is the sample standard deviation (n - 1)
  double ci_low = 0,
         ci_high = 0;  ///< 95% confidence interval of the mean (t-based); = mean if n < 2
  double min = 0, max = 0;
};

/// Mean, sample std, 95% CI. Non-finite values are skipped.
Summary summarize(const std::vector<double>& x);

/// b[i] - a[i] for the pairs whose members are both finite.
std::vector<double> paired_differences(const std::vector<double>& a, const std::vector<double>& b);

/// True when every finite value of `x` is 0 or 1 and there is at least one.
bool is_binary(const std::vector<double>& x);

/// True when the differences are all the same (to 1e-12 of their scale):
/// nothing varies from seed to seed, so there is nothing to test.
bool is_constant(const std::vector<double>& d);

struct PairedTest {
  std::size_t n = 0;   ///< pairs with both values finite
  Summary diff;        ///< of b - a
  double t = 0;        ///< t statistic; NaN when undefined
  double dof = 0;      ///< n - 1
  double p_value = 1;  ///< two-sided; NaN when undefined (n < 2 or constant difference)
};

/// Paired t-test of b - a (pairs with a non-finite member are skipped).
PairedTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

struct Wilcoxon {
  std::size_t n = 0;      ///< non-zero differences (zeros are dropped, Wilcoxon's convention)
  std::size_t zeros = 0;  ///< zero differences dropped
  double w_plus = 0, w_minus = 0;  ///< rank sums of the positive and negative differences
  double statistic = 0;            ///< min(w_plus, w_minus)
  bool exact = false;  ///< exact null distribution (n <= 50, no ties, no zeros), else normal
  double z = 0;        ///< normal approximation only (tie and continuity corrected); else NaN
  double p_value = 1;  ///< two-sided; NaN when n == 0
};

/// Wilcoxon signed-rank test of b - a. Exact for n <= 50 differences with no
/// ties and no zeros; otherwise the normal approximation with the tie
/// correction of the variance and a continuity correction of 1/2.
Wilcoxon wilcoxon_signed_rank(const std::vector<double>& a, const std::vector<double>& b);

struct McNemar {
  std::size_t n = 0;   ///< pairs with both values finite
  std::size_t b = 0;   ///< discordant pairs a = 1, b = 0 (the variant lost)
  std::size_t c = 0;   ///< discordant pairs a = 0, b = 1 (the variant won)
  double p_value = 1;  ///< min(1, 2 P(X <= min(b, c))), X ~ Bin(b + c, 1/2); 1 if b + c == 0
};

/// Exact McNemar test of paired 0/1 outcomes `a` (baseline) and `b`.
McNemar mcnemar_exact(const std::vector<double>& a, const std::vector<double>& b);

/// Two-sided exact binomial p-value of the discordant pair counts (b, c).
double mcnemar_exact_p(std::size_t b, std::size_t c);

struct Interval {
  double low = 0, high = 0;
};

/// The bootstrap's fixed seed: the same data give the same interval on
/// every machine and every run.
inline constexpr std::uint64_t kBootstrapSeed = 20240518;
inline constexpr std::size_t kBootstrapResamples = 10000;

/// Percentile bootstrap interval (`level`, e.g. 0.95) of the mean of `d`:
/// `resamples` resamples with replacement drawn by a mt19937_64 seeded with
/// `seed` (indices by rejection sampling, so no library-defined
/// distribution), the interval's ends the (1-level)/2 and (1+level)/2
/// quantiles of the resampled means (linear interpolation between order
/// statistics). Non-finite values are skipped; empty -> NaN.
Interval bootstrap_mean_ci(const std::vector<double>& d, std::uint64_t seed = kBootstrapSeed,
                           std::size_t resamples = kBootstrapResamples, double level = 0.95);

/// Holm's step-down adjusted p-values, in the input's order. Non-finite
/// entries (no test) are not part of the family and stay NaN.
std::vector<double> holm_adjust(const std::vector<double>& p);

/// Seeds (pairs) for a two-sided paired t-test at level `alpha` to detect a
/// mean difference `mean_d` with standard deviation `sd_d` at `power`:
/// ceil(((z_{1-alpha/2} + z_power) sd_d / mean_d)^2 + z_{1-alpha/2}^2 / 2),
/// the normal formula plus Guenther's (1981) t correction. NaN when
/// mean_d == 0 or sd_d is not positive.
double seeds_for_power_paired_t(double mean_d, double sd_d, double alpha = 0.05,
                                double power = 0.8);

/// Seeds (pairs) for McNemar's test at level `alpha` and `power` given the
/// discordant proportions p10 (baseline 1, variant 0) and p01, by Connor's
/// (1987) approximation: with psi = p10 + p01 and delta = p01 - p10,
/// n = ceil((z_{1-alpha/2} sqrt(psi) + z_power sqrt(psi - delta^2))^2 / delta^2).
/// NaN when delta == 0.
double seeds_for_power_mcnemar(double p10, double p01, double alpha = 0.05, double power = 0.8);

/// 95% Wilson score interval of a proportion k/n (better than the normal
/// approximation at small n or near 0 and 1).
void wilson_interval(std::size_t k, std::size_t n, double* low, double* high);

}  // namespace amflow::stats
