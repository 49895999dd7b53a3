// prepare() / feedback() / advance() must not touch the heap. This binary
// replaces the global operator new to count allocations inside a window.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "amflow/wbmpc/whole_body_mpc.hpp"

namespace {
std::atomic<long> g_count{0};
std::atomic<bool> g_on{false};
void* counted(std::size_t n) {
  if (g_on.load()) g_count.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* counted_aligned(std::size_t n, std::align_val_t al) {
  if (g_on.load()) g_count.fetch_add(1);
  const auto a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (std::max<std::size_t>(n, 1) + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

using namespace amflow::wbmpc;

TEST(WbmpcRealTime, CycleDoesNotAllocate) {
  Options opt = Options::with_default_bounds();
  opt.horizon = 15;
  opt.u_lower.segment<3>(kIdxF).setConstant(-1.0);  // active bounds on the way
  opt.u_upper.segment<3>(kIdxF).setConstant(1.0);
  WholeBodyMpc mpc(opt);
  StateVector x = StateVector::Zero();
  x.segment<kNq>(kIdxQ) = opt.q_nominal;
  mpc.initialize(x);
  // Sanity check that the counter works at all.
  g_on = true;
  { auto* probe = new int(3); delete probe; }
  g_on = false;
  ASSERT_EQ(g_count.load(), 1);
  g_count = 0;
  StateVector bad = x;
  bad(0) = NAN;
  for (int i = 0; i < 30; ++i) {
    for (int k = 0; k <= opt.horizon; ++k)
      mpc.set_reference_euler(k, Eigen::Vector3d(0.9, 0.1 * std::sin(0.2 * i), -0.1), Eigen::Vector3d::Zero());
    g_on = true;
    mpc.prepare();
    const ControlVector u = mpc.feedback(i == 20 ? bad : x);  // one fallback cycle too
    mpc.advance();
    g_on = false;
    x = mpc.model().step(x, u);
  }
  EXPECT_EQ(g_count.load(), 0);
  EXPECT_EQ(mpc.summary().fallback_count, 1);
}

}  // namespace
