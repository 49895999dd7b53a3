// A healthy plugin whose node type name ('counter') is already taken by testkit.
#include "amflow/sdk.hpp"

class Counter2 final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) { s.doc("another counter").default_rate(1); }
  void configure() override {}
  void step(amflow::Time) override {}
};

AMFLOW_PLUGIN(clashing_type, "1.0.0", amflow::node_type<Counter2>("counter"));
