#pragma once
/// @file
/// A fixed, log-spaced histogram of message ages (realtime mode, one per
/// measured input): adding a sample allocates nothing and costs one log10;
/// quantiles are interpolated inside a bin.
///
/// Bins: [0, 1 us) (linear), then 50 per decade from 1 us to 100 s (each bin
/// 10^(1/50) = 1.047 times as wide as the last: a quantile is within 4.7% of
/// the true one, within 1 us below 1 us), then [100 s, max]; 3.2 KB. Negative ages (a
/// stamp in the consumer's future: another clock) are counted separately and
/// enter the quantiles as 0; count, mean and max are exact.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace amflow {

class AgeHistogram {
 public:
  static constexpr int kPerDecade = 50;
  static constexpr int kDecades = 8;                    ///< 1 us .. 100 s
  static constexpr int kBins = kPerDecade * kDecades + 2;  ///< + [0, 1 us) + [100 s, inf)
  static constexpr double kLowNs = 1e3;

  /// Adds one age in ns.
  void add(std::int64_t age_ns) {
    ++count_;
    sum_ns_ += static_cast<double>(age_ns);
    max_ns_ = std::max(max_ns_, age_ns);
    if (age_ns < 0) {
      ++negative_;
      age_ns = 0;
    }
    min_ns_ = std::min(min_ns_, age_ns);
    ++bins_[static_cast<std::size_t>(bin_of(age_ns))];
  }

  std::uint64_t count() const { return count_; }
  std::uint64_t negative() const { return negative_; }
  double mean_seconds() const { return count_ ? sum_ns_ / static_cast<double>(count_) * 1e-9 : NAN; }
  double max_seconds() const { return count_ ? static_cast<double>(max_ns_) * 1e-9 : NAN; }

  /// The p-quantile (0 <= p <= 1) in seconds, NaN if empty: the value at
  /// rank p (n - 1) of the sorted samples, interpolated between neighbouring
  /// ranks (numpy's default), each rank's value placed evenly inside its bin
  /// (log-evenly in the log bins) and within the samples' range; the
  /// smallest and largest ranks are exact.
  double quantile_seconds(double p) const {
    if (count_ == 0) return NAN;
    const double r = std::clamp(p, 0.0, 1.0) * static_cast<double>(count_ - 1);
    const auto k = static_cast<std::uint64_t>(std::floor(r));
    const double lo = rank_ns(k), frac = r - static_cast<double>(k);
    if (frac == 0.0 || k + 1 >= count_) return lo * 1e-9;
    return (lo + frac * (rank_ns(k + 1) - lo)) * 1e-9;
  }

  /// The bin an age (ns, >= 0) falls in, and that bin's bounds in ns.
  static int bin_of(std::int64_t age_ns) {
    if (static_cast<double>(age_ns) < kLowNs) return 0;
    const int b =
        1 + static_cast<int>(std::floor(std::log10(static_cast<double>(age_ns) / kLowNs) * kPerDecade));
    return std::clamp(b, 1, kBins - 1);
  }
  static double bin_lower_ns(int b) {
    return b == 0 ? 0.0 : kLowNs * std::pow(10.0, static_cast<double>(b - 1) / kPerDecade);
  }
  static double bin_upper_ns(int b) {
    return b == kBins - 1 ? std::numeric_limits<double>::infinity() : bin_lower_ns(b + 1);
  }

 private:
  /// The estimated value of the sample of rank k (0-based).
  double rank_ns(std::uint64_t k) const {
    // The smallest and largest are known exactly.
    if (k == 0) return static_cast<double>(min_ns_);
    if (k + 1 == count_) return static_cast<double>(std::max<std::int64_t>(max_ns_, 0));
    std::uint64_t before = 0;
    int b = 0;
    for (; b < kBins - 1 && before + bins_[static_cast<std::size_t>(b)] <= k; ++b)
      before += bins_[static_cast<std::size_t>(b)];
    const auto c = static_cast<double>(bins_[static_cast<std::size_t>(b)]);
    const double u = (static_cast<double>(k - before) + 0.5) / c;
    // The bin's bounds, narrowed to the samples' range.
    const double mn = static_cast<double>(min_ns_), mx = static_cast<double>(std::max<std::int64_t>(max_ns_, 0));
    const double lo = std::max(bin_lower_ns(b), mn), hi = std::min(bin_upper_ns(b), mx);
    if (hi <= lo) return lo;
    if (b == 0 || lo <= 0.0) return lo + u * (hi - lo);
    return lo * std::pow(hi / lo, u);
  }

  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0, negative_ = 0;
  double sum_ns_ = 0.0;
  std::int64_t min_ns_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t max_ns_ = std::numeric_limits<std::int64_t>::min();
};

}  // namespace amflow
