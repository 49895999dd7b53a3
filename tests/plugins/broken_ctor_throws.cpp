// A node whose constructor throws (e.g. a driver that cannot open its device).
#include "amflow/sdk.hpp"

class NeedsHardware final : public amflow::Node {
 public:
  NeedsHardware() { throw std::runtime_error("serial device /dev/ttyACM7 not found"); }
  static void describe(amflow::NodeSpec& s) {
    s.doc("Throws from its constructor.").default_rate(10);
  }
  void configure() override {}
  void step(amflow::Time) override {}
};

AMFLOW_PLUGIN(broken_ctor_throws, "1.0.0", amflow::node_type<NeedsHardware>("needs_hardware"));
