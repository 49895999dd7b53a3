#pragma once
/// @file
/// Small-sample statistics for A/B comparisons: Student t quantiles and
/// tails, confidence intervals, the paired t-test.

#include <cstddef>
#include <vector>

namespace amflow::stats {

/// Regularised incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double incomplete_beta(double a, double b, double x);

/// P(T <= t) for Student's t with `dof` degrees of freedom (dof > 0).
double student_t_cdf(double t, double dof);

/// The p-quantile of Student's t with `dof` degrees of freedom.
double student_t_quantile(double p, double dof);

struct Summary {
  std::size_t n = 0;
  double mean = 0, std = 0;  ///< std is the sample standard deviation (n - 1)
  double ci_low = 0,
         ci_high = 0;  ///< 95% confidence interval of the mean (t-based); = mean if n < 2
  double min = 0, max = 0;
};

/// Mean, sample std, 95% CI. Non-finite values are skipped.
Summary summarize(const std::vector<double>& x);

struct PairedTest {
  std::size_t n = 0;   ///< pairs with both values finite
  Summary diff;        ///< of b - a
  double t = 0;        ///< t statistic
  double p_value = 1;  ///< two-sided; 1 if undefined (n < 2 or zero variance and mean)
};

/// Paired t-test of b - a (pairs with a non-finite member are skipped).
PairedTest paired_t_test(const std::vector<double>& a, const std::vector<double>& b);

/// 95% Wilson score interval of a proportion k/n (better than the normal
/// approximation at small n or near 0 and 1).
void wilson_interval(std::size_t k, std::size_t n, double* low, double* high);

}  // namespace amflow::stats
