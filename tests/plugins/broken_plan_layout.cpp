// A plugin built against another definition of amflow.msgs.EePlan: same
// type name and the same sizeof, but its waypoints lack the orientation, so
// the nested vector's element layout differs. Reading its plans as the
// framework's EePlan would be garbage; the loader must refuse it at load,
// naming the type and both layout fingerprints, before any node exists.
#include "amflow/sdk.hpp"

namespace old_sdk {

struct EeWaypoint {
  amflow::Time t;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double gripper_width = 0.0;
  template <class L>
  static void layout(L& l) {
    l("t", &EeWaypoint::t);
    l("position", &EeWaypoint::position);
    l("gripper_width", &EeWaypoint::gripper_width);
  }
};

struct EePlan {
  static constexpr std::string_view kTypeName = "amflow.msgs.EePlan";
  static constexpr bool kGuardFinite = true;
  amflow::Time stamp;
  std::vector<EeWaypoint> waypoints;
  template <class L>
  static void layout(L& l) {
    l("stamp", &EePlan::stamp);
    l("waypoints", &EePlan::waypoints);
  }
  template <class V>
  void visit(V& v) const {
    v("num_waypoints", waypoints.size());
  }
};
static_assert(sizeof(EePlan) == sizeof(amflow::msgs::EePlan));

}  // namespace old_sdk

class OldPlanner final : public amflow::Node {
 public:
  OldPlanner() { throw std::runtime_error("must not be constructed"); }
  static void describe(amflow::NodeSpec& s) {
    s.doc("Publishes plans of an outdated layout.")
        .default_rate(10)
        .output<old_sdk::EePlan>("plan", "end-effector plan");
  }
  void configure() override {}
  void step(amflow::Time) override {}
};

AMFLOW_PLUGIN(broken_plan_layout, "1.0.0", amflow::node_type<OldPlanner>("old_planner"));
