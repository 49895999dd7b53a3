#pragma once
/// @file
/// The seeded random generator every node must use (no global RNG).

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string_view>

namespace amflow {

/// A 64-bit Mersenne Twister with distributions implemented here, so that the
/// same seed gives the same numbers on every platform and standard library
/// (std::normal_distribution's algorithm is implementation-defined).
///
/// Each node gets its own stream, seeded from the run seed and the node's
/// name: adding a node to a pipeline does not change the others' numbers.
/// @note real-time safe; not thread-safe (one generator per node).
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}

  /// Seed derived from a run seed and a stream name (FNV-1a then splitmix64).
  static std::uint64_t derive_seed(std::uint64_t run_seed, std::string_view stream) {
    std::uint64_t h = 1469598103934665603ull;
    for (char c : stream) {
      h ^= static_cast<unsigned char>(c);
      h *= 1099511628211ull;
    }
    std::uint64_t z = run_seed + 0x9e3779b97f4a7c15ull + h;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

  /// Raw 64 random bits.
  std::uint64_t bits() { return engine_(); }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi] (inclusive).
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi) {
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1u;
    return lo + static_cast<std::int64_t>(span == 0 ? engine_() : engine_() % span);
  }
  /// Normal(mean, stddev) by the Marsaglia polar method.
  double normal(double mean = 0.0, double stddev = 1.0) {
    if (has_spare_) {
      has_spare_ = false;
      return mean + stddev * spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return mean + stddev * u * m;
  }
  /// The underlying engine, for std:: algorithms such as std::shuffle.
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace amflow
