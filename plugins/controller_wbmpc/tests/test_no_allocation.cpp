// prepare() / feedback() / advance() must not touch the heap. Allocations
// are counted by tests/support/alloc_counter (it replaces operator new).
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "amflow/wbmpc/whole_body_mpc.hpp"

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
  ASSERT_TRUE(amflow::test::AllocCounter::self_test());
  StateVector bad = x;
  bad(0) = NAN;
  for (int i = 0; i < 30; ++i) {
    for (int k = 0; k <= opt.horizon; ++k)
      mpc.set_reference_euler(k, Eigen::Vector3d(0.9, 0.1 * std::sin(0.2 * i), -0.1),
                              Eigen::Vector3d::Zero());
    amflow::test::AllocCounter::on();
    mpc.prepare();
    const ControlVector u = mpc.feedback(i == 20 ? bad : x);  // one fallback cycle too
    mpc.advance();
    amflow::test::AllocCounter::off();
    x = mpc.model().step(x, u);
  }
  EXPECT_EQ(amflow::test::AllocCounter::count(), 0);
  EXPECT_EQ(mpc.summary().fallback_count, 1);
}

}  // namespace
