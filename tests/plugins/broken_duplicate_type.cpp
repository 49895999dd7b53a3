// A plugin that declares the same node type name twice.
#include "amflow/sdk.hpp"

class A final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) { s.doc("first"); }
  void configure() override {}
  void step(amflow::Time) override {}
};
class B final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) { s.doc("second"); }
  void configure() override {}
  void step(amflow::Time) override {}
};

AMFLOW_PLUGIN(broken_duplicate_type, "1.0.0", amflow::node_type<A>("dup"),
              amflow::node_type<B>("dup"));
