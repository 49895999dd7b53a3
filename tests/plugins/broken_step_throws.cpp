// A node whose step() throws once sim time reaches 0.5 s.
#include "amflow/sdk.hpp"

class Flaky final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) {
    s.doc("Throws from step() from t = 0.5 s on.")
        .default_rate(100)
        .output<amflow::msgs::Scalar>("out", "t");
  }
  void configure() override { out_ = output<amflow::msgs::Scalar>("out"); }
  void step(amflow::Time now) override {
    if (now.seconds() >= 0.5) throw std::runtime_error("lost contact with the motor controller");
    auto m = out_.loan();
    m->stamp = now;
    m->value = now.seconds();
    out_.publish(std::move(m));
  }

 private:
  amflow::Output<amflow::msgs::Scalar> out_;
};

AMFLOW_PLUGIN(broken_step_throws, "1.0.0", amflow::node_type<Flaky>("flaky"));
