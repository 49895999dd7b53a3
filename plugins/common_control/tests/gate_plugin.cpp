// Test-only plugin (amflow_test_gates, not installed): nodes that pass a
// stream through until a time and then fail it in a chosen way, so the
// controllers' guards can be tested in closed loop before the engine has
// its `faults:` section.
#include <cmath>
#include <limits>
#include <type_traits>

#include "amflow/msgs/all.hpp"
#include "amflow/plugin.hpp"

namespace amflow::test_gates {

/// BaseState: from stop_at on, drop (nothing more), unreliable (flagged),
/// nan (position NaN) or freeze (the last sample again, its old stamp).
class StateGate final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Passes a BaseState through until stop_at, then fails it (test gate).")
        .input<msgs::BaseState>("in", "state")
        .output<msgs::BaseState>("out", "the state, failed from stop_at on");
    s.param("stop_at", 1.0, "when the stream fails").unit("s").min(0.0);
    s.param("mode", "drop", "how it fails").choices({"drop", "unreliable", "nan", "freeze"});
  }
  void configure() override {
    in_ = input<msgs::BaseState>("in");
    out_ = output<msgs::BaseState>("out");
    stop_ = Time::from_seconds(param<double>("stop_at"));
    mode_ = param<std::string>("mode");
  }
  void step(Time now) override {
    const auto x = in_.latest();
    if (!x) return;
    if (now < stop_) {
      last_ = *x;
    } else if (mode_ == "drop") {
      return;
    }
    auto m = out_.loan();
    *m = now < stop_ || mode_ == "freeze" ? last_ : *x;
    if (now >= stop_ && mode_ == "unreliable") m->flags |= msgs::BaseState::kUnreliable;
    if (now >= stop_ && mode_ == "nan") m->p.x() = std::numeric_limits<double>::quiet_NaN();
    out_.publish(std::move(m));
  }

 private:
  Input<msgs::BaseState> in_;
  Output<msgs::BaseState> out_;
  Time stop_;
  std::string mode_;
  msgs::BaseState last_;
};

/// EePlan: passed through until stop_at, then nothing (a stalled policy).
class PlanGate final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Passes an EePlan through until stop_at, then stops (test gate).")
        .input<msgs::EePlan>("in", "plan")
        .output<msgs::EePlan>("out", "the plan until stop_at");
    s.param("stop_at", 1.0, "when the stream stops").unit("s").min(0.0);
  }
  void configure() override {
    in_ = input<msgs::EePlan>("in");
    out_ = output<msgs::EePlan>("out");
    stop_ = Time::from_seconds(param<double>("stop_at"));
  }
  void step(Time now) override {
    const auto x = in_.latest();
    if (!x || now >= stop_ || !in_.updated()) return;
    auto m = out_.loan();
    *m = *x;
    out_.publish(std::move(m));
  }

 private:
  Input<msgs::EePlan> in_;
  Output<msgs::EePlan> out_;
  Time stop_;
};

/// Any message: passed through until stop_at, then nothing (a dead sensor).
/// WholeBodyCommand: from stop_at on its force is multiplied by `scale`
/// instead (a controller gone out of bounds), when scale != 1.
template <class T>
class DropGate final : public Node {
 public:
  static void describe(NodeSpec& s) {
    s.doc("Passes messages through until stop_at, then drops them (test gate).")
        .template input<T>("in", "messages", InputOptions{.queue = 256})
        .template output<T>("out", "the messages until stop_at");
    s.param("stop_at", 1.0, "when the stream stops").unit("s").min(0.0);
    s.param("scale", 1.0, "WholeBodyCommand only: from stop_at, f *= scale instead of dropping");
  }
  void configure() override {
    in_ = this->template input<T>("in");
    out_ = this->template output<T>("out");
    stop_ = Time::from_seconds(param<double>("stop_at"));
    scale_ = param<double>("scale");
  }
  void step(Time now) override {
    while (auto x = in_.pop()) {
      if constexpr (std::is_same_v<T, msgs::WholeBodyCommand>) {
        if (now >= stop_ && scale_ != 1.0) {
          auto m = out_.loan();
          *m = *x;
          m->f *= scale_;
          out_.publish(std::move(m));
          continue;
        }
      }
      if (now >= stop_) continue;
      auto m = out_.loan();
      *m = *x;
      out_.publish(std::move(m));
    }
  }

 private:
  Input<T> in_;
  Output<T> out_;
  Time stop_;
  double scale_ = 1.0;
};

}  // namespace amflow::test_gates

AMFLOW_PLUGIN(
    test_gates, "0.1.0", amflow::node_type<amflow::test_gates::StateGate>("state_gate"),
    amflow::node_type<amflow::test_gates::PlanGate>("plan_gate"),
    amflow::node_type<amflow::test_gates::DropGate<amflow::msgs::PointCloud>>("cloud_gate"),
    amflow::node_type<amflow::test_gates::DropGate<amflow::msgs::Imu>>("imu_gate"),
    amflow::node_type<amflow::test_gates::DropGate<amflow::msgs::WholeBodyCommand>>(
        "command_gate"));
