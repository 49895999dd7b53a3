#pragma once
// Counts heap allocations in a window, for "this real-time path never
// allocates" tests and benchmarks. Linking the `amflow_alloc_counter` object
// library replaces the global operator new/delete of that binary (only
// that binary: use it in a test or benchmark executable of its own).
namespace amflow::test {

struct AllocCounter {
  static void on();     ///< start counting (the count is kept)
  static void off();    ///< stop counting
  static void reset();  ///< count = 0
  static long count();  ///< allocations made while counting was on
  /// True when one heap allocation is counted as one: call it before
  /// trusting a zero. Leaves counting off and the count at 0.
  static bool self_test();
};

}  // namespace amflow::test
