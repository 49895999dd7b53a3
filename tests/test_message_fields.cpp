// Each standard message's fields(), the one list its layout fingerprint,
// recorded columns, units and frames come from: it names every member (a
// member added to a struct but not to its fields() fails here), it derives
// the fingerprints and columns the two hand-written lists of SDK ABI 3 gave,
// and a type with those older lists still records.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "amflow/framework/recorder.hpp"
#include "amflow/msgs/all.hpp"

using namespace amflow;

namespace {

// The number of members of an aggregate, counted independently of fields():
// the largest N for which T{x1, ..., xN} compiles, where each x converts to
// anything (so no brace elision happens).
struct AnyMember {
  template <class T>
  operator T() const;  // declared only: used in unevaluated contexts
};
template <class T, class... A>
constexpr std::size_t member_count() {
  if constexpr (requires { T{std::declval<A>()..., std::declval<AnyMember>()}; })
    return member_count<T, A..., AnyMember>();
  else
    return sizeof...(A);
}

template <class T>
std::vector<std::string> names_of() {
  std::vector<std::string> n;
  for (const FieldDesc& d : field_table<T>()) n.emplace_back(d.name);
  return n;
}

template <class T>
void expect_every_member_described(const char* what) {
  static_assert(std::is_aggregate_v<T>);
  EXPECT_EQ(field_table<T>().size(), member_count<T>())
      << what << ": a member is missing from fields() (or fields() names one twice)";
  const auto n = names_of<T>();
  EXPECT_EQ(std::set<std::string>(n.begin(), n.end()).size(), n.size()) << what;
}

/// A message that gained a member its fields() does not name.
struct Forgotten {
  static constexpr std::string_view kTypeName = "test.Forgotten";
  Time stamp;
  double a = 0.0;
  double b = 0.0;  // added later, not in fields()
  template <class F>
  static constexpr void fields(F& f) {
    f("stamp", &Forgotten::stamp, {.unit = "s", .record = Record::kNo});
    f("a", &Forgotten::a, {.unit = "m"});
  }
};

}  // namespace

TEST(MessageFields, EveryMemberOfEveryStandardMessageIsDescribed) {
  expect_every_member_described<msgs::BaseState>("BaseState");
  expect_every_member_described<msgs::EeWaypoint>("EeWaypoint");
  expect_every_member_described<msgs::EePlan>("EePlan");
  expect_every_member_described<msgs::Image>("Image");
  expect_every_member_described<msgs::Imu>("Imu");
  expect_every_member_described<msgs::JointState>("JointState");
  expect_every_member_described<msgs::Point>("Point");
  expect_every_member_described<msgs::PointCloud>("PointCloud");
  expect_every_member_described<msgs::Pose>("Pose");
  expect_every_member_described<msgs::Scalar>("Scalar");
  expect_every_member_described<msgs::TaskStatus>("TaskStatus");
  expect_every_member_described<msgs::WholeBodyCommand>("WholeBodyCommand");
  // The check itself sees a forgotten member.
  EXPECT_EQ(member_count<Forgotten>(), 3u);
  EXPECT_EQ(field_table<Forgotten>().size(), 2u);
}

TEST(MessageFields, TablesAreConstexprWithTypesUnitsAndFrames) {
  constexpr auto imu = field_table<msgs::Imu>();
  static_assert(imu.size() == 3);
  static_assert(imu[1].name == "angular_velocity" && imu[1].type == "Vector3d");
  static_assert(imu[1].unit == "rad/s" && imu[1].frame == "imu");
  static_assert(imu[0].record == Record::kNo);
  constexpr auto plan = field_table<msgs::EePlan>();
  static_assert(plan[1].type == "vector<struct>" && plan[1].record == Record::kElements);
  static_assert(plan[1].elements.size() == 4 && plan[1].elements[2].frame == "world_R_ee");
  static_assert(field_table<msgs::PointCloud>()[2].elements[0].unit == "m");
  static_assert(field_table<msgs::Scalar>()[1].unit == kUnitOfPort);
  // The framework's MessageType carries the same table.
  const auto& t = message_type<msgs::WholeBodyCommand>();
  ASSERT_EQ(t.fields.size(), 5u);
  EXPECT_EQ(t.fields[2].name, "tau");
  EXPECT_EQ(t.fields[2].unit, "N m");
  EXPECT_EQ(t.fields[2].frame, "body");
  EXPECT_EQ(t.fields[3].type, "vector<float64>");
}

// The standard messages as SDK ABI 3 declared them (layout() and visit()),
// for two of them: the fields() of ABI 4 give the same fingerprints.
namespace abi3 {
struct BaseState {
  static constexpr std::string_view kTypeName = "amflow.msgs.BaseState";
  Time stamp;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d eta = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  std::uint32_t flags = 0;
  template <class L>
  static void layout(L& l) {
    l("stamp", &BaseState::stamp);
    l("p", &BaseState::p);
    l("v", &BaseState::v);
    l("eta", &BaseState::eta);
    l("omega", &BaseState::omega);
    l("flags", &BaseState::flags);
  }
  template <class V>
  void visit(V& v_) const {
    v_("p", p);
    v_("v", v);
    v_("eta", eta);
    v_("omega", omega);
    v_("flags", flags);
  }
};
struct EeWaypoint {
  Time t;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double gripper_width = 0.0;
  template <class L>
  static void layout(L& l) {
    l("t", &EeWaypoint::t);
    l("position", &EeWaypoint::position);
    l("orientation", &EeWaypoint::orientation);
    l("gripper_width", &EeWaypoint::gripper_width);
  }
};
struct EePlan {
  static constexpr std::string_view kTypeName = "amflow.msgs.EePlan";
  static constexpr bool kGuardFinite = true;
  Time stamp;
  std::vector<EeWaypoint> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &EePlan::stamp);
    l("waypoints", &EePlan::waypoints);
  }
  template <class V>
  void visit(V& v) const {
    v("num_waypoints", waypoints.size());
    for (const auto& w : waypoints) {
      v("position", w.position);
      v("orientation", w.orientation);
      v("gripper_width", w.gripper_width);
    }
  }
};
}  // namespace abi3

TEST(MessageFields, FingerprintsAndColumnsAreThoseOfTheOlderLists) {
  EXPECT_EQ(layout_fingerprint<msgs::BaseState>(), layout_fingerprint<abi3::BaseState>());
  EXPECT_EQ(layout_fingerprint<msgs::EePlan>(), layout_fingerprint<abi3::EePlan>());
  // A type with only the older lists still records, without units.
  EXPECT_TRUE(message_type<abi3::EePlan>().fields.empty());
  abi3::EePlan old_plan;
  msgs::EePlan plan;
  old_plan.waypoints.resize(2);
  plan.waypoints.resize(2);
  EXPECT_EQ(field_columns(message_type<abi3::EePlan>(), &old_plan),
            field_columns(message_type<msgs::EePlan>(), &plan));
  const abi3::BaseState old_state;
  const msgs::BaseState state;
  EXPECT_EQ(field_columns(message_type<abi3::BaseState>(), &old_state),
            field_columns(message_type<msgs::BaseState>(), &state));
  for (const auto& c : field_column_info(message_type<abi3::BaseState>(), &old_state))
    EXPECT_EQ(c.unit + c.frame, "") << c.name;
}

namespace {
std::string join(const std::vector<FieldColumn>& cols) {
  std::string s;
  for (const auto& c : cols) {
    s += s.empty() ? "" : " ";
    s += c.name;
    if (!c.unit.empty() || !c.frame.empty()) s += "[" + c.unit + ";" + c.frame + "]";
  }
  return s;
}
template <class T>
std::string columns_of(const T& m) {
  return join(field_column_info(message_type<T>(), &m));
}
}  // namespace

TEST(MessageFields, RecordedColumnsCarryTheirFieldsUnitsAndFrames) {
  // The columns recording wrote before fields() existed (PointCloud's two
  // now follow the declaration order), each with its unit and frame.
  EXPECT_EQ(columns_of(msgs::BaseState{}),
            "p.x[m;world] p.y[m;world] p.z[m;world] v.x[m/s;world] v.y[m/s;world] "
            "v.z[m/s;world] eta.x[rad;world_R_body] eta.y[rad;world_R_body] "
            "eta.z[rad;world_R_body] omega.x[rad/s;body] omega.y[rad/s;body] "
            "omega.z[rad/s;body] flags[1;]");
  msgs::EePlan plan;
  plan.waypoints.resize(2);
  EXPECT_EQ(columns_of(plan),
            "num_waypoints[1;] position.x[m;world] position.y[m;world] position.z[m;world] "
            "orientation.w[1;world_R_ee] orientation.x[1;world_R_ee] orientation.y[1;world_R_ee] "
            "orientation.z[1;world_R_ee] gripper_width[m;] position#1.x[m;world] "
            "position#1.y[m;world] position#1.z[m;world] orientation#1.w[1;world_R_ee] "
            "orientation#1.x[1;world_R_ee] orientation#1.y[1;world_R_ee] "
            "orientation#1.z[1;world_R_ee] gripper_width#1[m;]");
  EXPECT_EQ(columns_of(msgs::Image{}), "width[px;] height[px;]");
  EXPECT_EQ(columns_of(msgs::Imu{}),
            "angular_velocity.x[rad/s;imu] angular_velocity.y[rad/s;imu] "
            "angular_velocity.z[rad/s;imu] linear_acceleration.x[m/s^2;imu] "
            "linear_acceleration.y[m/s^2;imu] linear_acceleration.z[m/s^2;imu]");
  msgs::JointState j;
  j.position = {1, 2};
  j.velocity = {1, 2};
  j.reference = {3};
  EXPECT_EQ(columns_of(j),
            "position[0][rad|m;] position[1][rad|m;] velocity[0][rad/s|m/s;] "
            "velocity[1][rad/s|m/s;] reference[0][rad|m;]");
  msgs::PointCloud c;
  c.points.resize(3);
  EXPECT_EQ(columns_of(c), "duration[s;] num_points[1;]");
  EXPECT_EQ(columns_of(msgs::Pose{}),
            "position.x[m;parent] position.y[m;parent] position.z[m;parent] "
            "orientation.w[1;parent_R_child] orientation.x[1;parent_R_child] "
            "orientation.y[1;parent_R_child] orientation.z[1;parent_R_child]");
  EXPECT_EQ(columns_of(msgs::Scalar{}), "value[(port);]");
  EXPECT_EQ(columns_of(msgs::TaskStatus{}),
            "success[1;] progress[m;] lateral_error[m;] target_position.x[m;world] "
            "target_position.y[m;world] target_position.z[m;world] "
            "target_orientation.w[1;world_R_target] target_orientation.x[1;world_R_target] "
            "target_orientation.y[1;world_R_target] target_orientation.z[1;world_R_target] "
            "tool_tip.x[m;world] tool_tip.y[m;world] tool_tip.z[m;world]");
  msgs::WholeBodyCommand w;
  w.q_ref = {1, 2, 3, 4};
  EXPECT_EQ(columns_of(w),
            "f.x[N;world] f.y[N;world] f.z[N;world] tau.x[N m;body] tau.y[N m;body] "
            "tau.z[N m;body] q_ref[0][rad;] q_ref[1][rad;] q_ref[2][rad;] q_ref[3][rad;] "
            "gripper_width[m;]");
}

TEST(MessageFields, TheGuardAndTheRecorderSeeTheSameFields) {
  // The finite guard checks what recording records, in the same order.
  msgs::EePlan plan;
  plan.waypoints.resize(2);
  plan.waypoints[1].orientation.coeffs()[0] = std::nan("");  // x of the second waypoint
  detail::FiniteCheck check;
  message_type<msgs::EePlan>().visit(&plan, check);
  EXPECT_FALSE(check.ok);
  EXPECT_EQ(check.bad_field, "orientation");
  EXPECT_EQ(check.bad_index, 1u);  // w, x, y, z: x
}
