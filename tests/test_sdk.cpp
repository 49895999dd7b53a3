// SDK pieces plugin authors use directly: time, the seeded generator,
// rotations, message flattening and the output pool.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <set>

#include "amflow/framework/ports_impl.hpp"
#include "amflow/framework/recorder.hpp"
#include "amflow/math/rotation.hpp"
#include "amflow/msgs/all.hpp"
#include "amflow/ports.hpp"
#include "amflow/rng.hpp"

using namespace amflow;

TEST(Time, ConvertsAndSchedulesWithoutDrift) {
  EXPECT_EQ(Time::from_seconds(1.5).ns, 1500000000);
  EXPECT_EQ(Time::from_seconds(-0.25).ns, -250000000);
  EXPECT_DOUBLE_EQ(Time{2500000000}.seconds(), 2.5);
  EXPECT_EQ(activation_time(30, 30.0).ns, 1000000000);
  EXPECT_EQ(activation_time(1, 30.0).ns, 33333333);
  EXPECT_EQ(activation_time(3000, 30.0).ns, 100000000000);
}

TEST(Rng, SameSeedSameNumbersAndKnownMoments) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.bits(), b.bits());
  EXPECT_NE(Rng(42).bits(), c.bits());
  // First output of the standard mt19937_64 seeded with 5489 (C++ standard, [rand.predef]:
  // the 10000th is 9981545732273789042); checks we use the standard engine.
  Rng d(5489);
  for (int i = 0; i < 9999; ++i) d.bits();
  EXPECT_EQ(d.bits(), 9981545732273789042ull);
  Rng n(7);
  const int N = 200000;
  double s = 0, s2 = 0, s4 = 0;
  for (int i = 0; i < N; ++i) {
    const double x = n.normal(1.0, 2.0);
    s += x;
    s2 += (x - 1) * (x - 1);
    s4 += std::pow((x - 1) / 2.0, 4);
  }
  EXPECT_NEAR(s / N, 1.0, 4 * 2.0 / std::sqrt(N));
  EXPECT_NEAR(s2 / N, 4.0, 0.05);
  EXPECT_NEAR(s4 / N, 3.0, 0.06);  // kurtosis of a normal
  double u = 0;
  for (int i = 0; i < N; ++i) u += n.uniform(-1, 3);
  EXPECT_NEAR(u / N, 1.0, 0.02);
  EXPECT_NE(Rng::derive_seed(1, "a"), Rng::derive_seed(1, "b"));
  EXPECT_NE(Rng::derive_seed(1, "a"), Rng::derive_seed(2, "a"));
}

TEST(Rotation, EulerZyxMatchesAxisAngleProductAndRoundTrips) {
  const Eigen::Vector3d eta(0.3, -0.4, 2.0);
  const Eigen::Matrix3d R = math::euler_zyx_to_rotation(eta);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_TRUE(R.isApprox(Rz * Ry * Rx, 1e-14));
  EXPECT_TRUE(math::rotation_to_euler_zyx(R).isApprox(eta, 1e-12));
}

TEST(Rotation, ToIsometryMapsPointsLikeRotateThenTranslate) {
  const Eigen::Vector3d p(0.3, -1.2, 2.0);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()));
  // An unnormalised quaternion (x3) is the same rotation.
  const Eigen::Quaterniond q3(3 * q.w(), 3 * q.x(), 3 * q.y(), 3 * q.z());
  const Eigen::Isometry3d T = math::to_isometry(p, q3);
  const Eigen::Vector3d x(0.5, 0.25, -1.0);
  EXPECT_LT((T * x - (q.toRotationMatrix() * x + p)).norm(), 1e-12);
  EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

// The two rot6d conventions pinned to numbers. R is Rz(30 deg) Ry(20 deg)
// Rx(10 deg); its entries are written out (to 1e-12) from the formulas of a
// ZYX rotation, independently of Eigen. amflow's rot6d is R's first two
// columns; pytorch3d's matrix_to_rotation_6d (Diffusion Policy, UMI) is
// `matrix[..., :2, :].reshape(6)`, R's first two rows; its
// rotation_6d_to_matrix stacks b1, b2, b3 as rows (`torch.stack(..., dim=-2)`).
TEST(Rotation, Rot6dConventionsArePinnedToNumbers) {
  const double d = M_PI / 180;
  const double cz = std::cos(30 * d), sz = std::sin(30 * d), cy = std::cos(20 * d),
               sy = std::sin(20 * d), cx = std::cos(10 * d), sx = std::sin(10 * d);
  Eigen::Matrix3d R;
  R << cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,  //
      sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,   //
      -sy, cy * sx, cy * cx;
  ASSERT_TRUE(math::euler_zyx_to_rotation({10 * d, 20 * d, 30 * d}).isApprox(R, 1e-12));
  // The same entries as decimals (cos 30 cos 20 = 0.813797681..., ...).
  EXPECT_NEAR(R(0, 0), 0.8137976813493738, 1e-12);
  EXPECT_NEAR(R(0, 1), -0.4409696105298823, 1e-12);
  EXPECT_NEAR(R(1, 0), 0.4698463103929542, 1e-12);
  EXPECT_NEAR(R(2, 0), -0.3420201433256687, 1e-12);
  Eigen::Matrix<double, 6, 1> amflow, p3d;
  amflow << R(0, 0), R(1, 0), R(2, 0), R(0, 1), R(1, 1), R(2, 1);
  p3d << R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2);
  EXPECT_TRUE(math::rotation_to_rot6d(R).isApprox(amflow, 1e-15));
  EXPECT_TRUE(math::rotation_to_rot6d_pytorch3d(R).isApprox(p3d, 1e-15));
  EXPECT_GT((amflow - p3d).norm(), 0.5);  // not the same numbers: a mix-up shows
  EXPECT_TRUE(math::rot6d_to_rotation(amflow).isApprox(R, 1e-12));
  EXPECT_TRUE(math::rot6d_pytorch3d_to_rotation(p3d).isApprox(R, 1e-12));
  // pytorch3d's decoding of a non-orthonormal 6D vector, by its own
  // formulas: b1 = a1/|a1|, b2 = normalize(a2 - (b1.a2) b1), rows b1 b2 b1xb2.
  Eigen::Matrix<double, 6, 1> raw;
  raw << 2, 0, 0, 1, 3, 0;
  Eigen::Matrix3d want;
  want << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  EXPECT_TRUE(math::rot6d_pytorch3d_to_rotation(raw).isApprox(want, 1e-15));
  raw << 0, 2, 0, 0, 1, 5;  // b1 = y, b2 = z, b3 = x: rows
  want << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  EXPECT_TRUE(math::rot6d_pytorch3d_to_rotation(raw).isApprox(want, 1e-15));
  // amflow's decoding of the same vector has them as columns.
  EXPECT_TRUE(math::rot6d_to_rotation(raw).isApprox(want.transpose(), 1e-15));
}

TEST(Rotation, Rot6dRoundTripsAndOrthonormalises) {
  const Eigen::Matrix3d R = math::euler_zyx_to_rotation({0.1, 0.7, -1.2});
  EXPECT_TRUE(math::rot6d_to_rotation(math::rotation_to_rot6d(R)).isApprox(R, 1e-14));
  Eigen::Matrix<double, 6, 1> noisy = 3.0 * math::rotation_to_rot6d(R);
  noisy(4) += 0.2;
  const Eigen::Matrix3d Q = math::rot6d_to_rotation(noisy);
  EXPECT_TRUE((Q.transpose() * Q).isApprox(Eigen::Matrix3d::Identity(), 1e-14));
  EXPECT_NEAR(Q.determinant(), 1.0, 1e-14);
  EXPECT_TRUE(Q.col(0).isApprox(R.col(0), 1e-14));  // first column only rescaled
}

TEST(Rotation, So3ExpLogAreInverseAndMatchRodrigues) {
  const Eigen::Vector3d w(0.3, -0.2, 0.9);
  const Eigen::Matrix3d K = math::skew(w / w.norm());
  const double th = w.norm();
  const Eigen::Matrix3d rodrigues =
      Eigen::Matrix3d::Identity() + std::sin(th) * K + (1 - std::cos(th)) * K * K;
  EXPECT_TRUE(math::so3_exp(w).isApprox(rodrigues, 1e-14));
  EXPECT_TRUE(math::so3_log(math::so3_exp(w)).isApprox(w, 1e-12));
  EXPECT_NEAR(math::wrap_angle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(math::wrap_angle(-0.5), -0.5, 1e-15);
}

TEST(Messages, FlattenToNamedColumns) {
  msgs::BaseState s;
  s.p = {1, 2, 3};
  const auto cols = field_columns(message_type<msgs::BaseState>(), &s);
  ASSERT_EQ(cols.size(), 13u);
  EXPECT_EQ(cols[0], "p.x");
  EXPECT_EQ(cols[11], "omega.z");
  msgs::WholeBodyCommand c;
  c.q_ref = {0, 1, 2, 3};
  const auto cc = field_columns(message_type<msgs::WholeBodyCommand>(), &c);
  EXPECT_EQ(cc[6], "q_ref[0]");
  EXPECT_TRUE(message_type<msgs::WholeBodyCommand>().guard_finite);
  EXPECT_FALSE(message_type<msgs::Imu>().guard_finite);
  msgs::EePlan plan;
  plan.waypoints.resize(2);
  const auto pc = field_columns(message_type<msgs::EePlan>(), &plan);
  EXPECT_EQ(pc[1], "position.x");
  EXPECT_EQ(pc[9], "position#1.x");
}

TEST(Ports, PoolNeverReusesAMessageSomeoneStillHolds) {
  OutputPortImpl out("o", message_type<msgs::Scalar>());
  InputPortImpl in("i", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  Output<msgs::Scalar> h(&out);
  auto a = h.loan();
  a->value = 1;
  h.publish(a);
  const msgs::Scalar* first = a.get();
  a.reset();
  auto b = h.loan();  // the input still holds the first message
  EXPECT_NE(b.get(), first);
  b->value = 2;
  h.publish(b);
  b.reset();
  auto c = h.loan();  // now the first one is free again
  EXPECT_EQ(c.get(), first);
  EXPECT_EQ(Input<msgs::Scalar>(&in).latest()->value, 2.0);
}

TEST(Ports, QueueKeepsTheLastNAndCountsDrops) {
  OutputPortImpl out("o", message_type<msgs::Scalar>());
  InputPortImpl in("i", message_type<msgs::Scalar>(), InputOptions{true, true, 2});
  out.connect(&in);
  Output<msgs::Scalar> h(&out);
  Input<msgs::Scalar> r(&in);
  for (int i = 1; i <= 3; ++i) {
    msgs::Scalar m;
    m.value = i;
    h.publish(m);
  }
  EXPECT_EQ(r.received(), 3u);
  EXPECT_EQ(r.dropped(), 1u);
  EXPECT_EQ(r.queued(), 2u);
  EXPECT_EQ(r.pop()->value, 2.0);
  EXPECT_EQ(r.pop()->value, 3.0);
  EXPECT_EQ(r.pop(), nullptr);
  EXPECT_EQ(r.latest()->value, 3.0);
  EXPECT_TRUE(r.updated());
  in.mark_seen();
  EXPECT_FALSE(r.updated());
}

TEST(Ports, HeldOutputsWaitForTheEngine) {
  OutputPortImpl out("o", message_type<msgs::Scalar>());
  InputPortImpl in("i", message_type<msgs::Scalar>(), {});
  out.connect(&in);
  out.set_deferred(true);
  Output<msgs::Scalar> h(&out);
  EXPECT_TRUE(h.connected());
  h.publish(msgs::Scalar{});
  EXPECT_EQ(in.received(), 0u);
  out.flush(false);  // a faulted step: dropped
  EXPECT_EQ(in.received(), 0u);
  h.publish(msgs::Scalar{});
  out.flush(true);
  EXPECT_EQ(in.received(), 1u);
  EXPECT_EQ(out.published(), 2u);
}

TEST(Ports, GuardRejectsNonFiniteCommands) {
  OutputPortImpl out("command", message_type<msgs::WholeBodyCommand>());
  InputPortImpl in("i", message_type<msgs::WholeBodyCommand>(), {});
  out.connect(&in);
  Output<msgs::WholeBodyCommand> h(&out);
  msgs::WholeBodyCommand c;
  c.q_ref = {0, INFINITY, 0, 0};
  EXPECT_FALSE(h.publish(c));
  EXPECT_EQ(out.rejected(), 1u);
  EXPECT_EQ(out.rejected_field(), "q_ref");
  EXPECT_EQ(out.rejected_index(), 1u);
  EXPECT_EQ(in.received(), 0u);
  c.q_ref[1] = 0;
  EXPECT_TRUE(h.publish(c));
  EXPECT_EQ(in.received(), 1u);
}

// Two definitions of a message with the same type name and the same sizeof,
// whose nested vector element differs (a field moved): what a plugin built
// against an older SDK would bring.
namespace layout_a {
struct Waypoint {
  Time t;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double gripper_width = 0.0;
  template <class L>
  static void layout(L& l) {
    l("t", &Waypoint::t);
    l("position", &Waypoint::position);
    l("gripper_width", &Waypoint::gripper_width);
  }
};
struct Plan {
  static constexpr std::string_view kTypeName = "test.Plan";
  Time stamp;
  std::vector<Waypoint> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &Plan::stamp);
    l("waypoints", &Plan::waypoints);
  }
  template <class V>
  void visit(V&) const {}
};
}  // namespace layout_a
namespace layout_b {
struct Waypoint {
  Time t;
  double gripper_width = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  template <class L>
  static void layout(L& l) {
    l("t", &Waypoint::t);
    l("gripper_width", &Waypoint::gripper_width);
    l("position", &Waypoint::position);
  }
};
struct Plan {
  static constexpr std::string_view kTypeName = "test.Plan";
  Time stamp;
  std::vector<Waypoint> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &Plan::stamp);
    l("waypoints", &Plan::waypoints);
  }
  template <class V>
  void visit(V&) const {}
};
}  // namespace layout_b
namespace layout_c {  // layout_a again, under other C++ names
struct Wp {
  Time t;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double gripper_width = 0.0;
  template <class L>
  static void layout(L& l) {
    l("t", &Wp::t);
    l("position", &Wp::position);
    l("gripper_width", &Wp::gripper_width);
  }
};
struct Plan {
  static constexpr std::string_view kTypeName = "test.Plan";
  Time stamp;
  std::vector<Wp> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &Plan::stamp);
    l("waypoints", &Plan::waypoints);
  }
  template <class V>
  void visit(V&) const {}
};
}  // namespace layout_c

TEST(Messages, FingerprintSeesANestedElementLayoutThatSizeofMisses) {
  static_assert(sizeof(layout_a::Plan) == sizeof(layout_b::Plan));
  static_assert(sizeof(layout_a::Waypoint) == sizeof(layout_b::Waypoint));
  const auto& a = message_type<layout_a::Plan>();
  const auto& b = message_type<layout_b::Plan>();
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.size, b.size);
  EXPECT_NE(a.fingerprint, b.fingerprint);
  // The fingerprint depends on the layout, not on the C++ names of the types.
  EXPECT_EQ(a.fingerprint, message_type<layout_c::Plan>().fingerprint);
}

TEST(Messages, StandardTypesHaveDistinctStableFingerprints) {
  const std::vector<const MessageType*> all = {
      &message_type<msgs::BaseState>(),  &message_type<msgs::EePlan>(),
      &message_type<msgs::Image>(),      &message_type<msgs::Imu>(),
      &message_type<msgs::JointState>(), &message_type<msgs::PointCloud>(),
      &message_type<msgs::Pose>(),       &message_type<msgs::Scalar>(),
      &message_type<msgs::TaskStatus>(), &message_type<msgs::WholeBodyCommand>()};
  std::set<std::uint64_t> seen;
  for (const auto* t : all) {
    EXPECT_NE(t->fingerprint, 0u) << t->name;
    EXPECT_TRUE(seen.insert(t->fingerprint).second) << t->name;
    EXPECT_EQ(t->size > 0, true);
  }
  EXPECT_EQ(layout_fingerprint<msgs::Scalar>(), message_type<msgs::Scalar>().fingerprint);
}

#include "amflow/math/plan_sampling.hpp"

TEST(PlanSampling, InterpolatesOnSe3AndHoldsTheEnds) {
  msgs::EePlan plan;
  msgs::EeWaypoint a, b;
  a.t = Time::from_seconds(1.0);
  a.position = {0, 0, 1};
  a.gripper_width = 0.02;
  b.t = Time::from_seconds(1.5);
  b.position = {1, -2, 1};
  b.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()));
  b.gripper_width = 0.06;
  plan.waypoints = {a, b};
  const auto mid = math::sample_plan(plan, Time::from_seconds(1.125));  // a quarter of the way
  EXPECT_TRUE(mid.valid);
  EXPECT_FALSE(mid.held);
  EXPECT_TRUE(mid.position.isApprox(Eigen::Vector3d(0.25, -0.5, 1), 1e-12));
  EXPECT_NEAR(mid.gripper_width, 0.03, 1e-12);
  // Slerp about a fixed axis: a quarter of the angle, same axis.
  const Eigen::AngleAxisd aa(mid.orientation);
  EXPECT_NEAR(aa.angle(), 0.3, 1e-12);
  EXPECT_TRUE(aa.axis().isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  const auto before = math::sample_plan(plan, Time::from_seconds(0.2));
  EXPECT_TRUE(before.position.isApprox(a.position));
  EXPECT_FALSE(before.held);
  const auto after = math::sample_plan(plan, Time::from_seconds(9.0));
  EXPECT_TRUE(after.position.isApprox(b.position));
  EXPECT_TRUE(after.held);
  EXPECT_FALSE(math::sample_plan(msgs::EePlan{}, Time{}).valid);
}
