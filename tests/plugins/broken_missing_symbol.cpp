// A plugin that needs a symbol nothing provides: dlopen() must fail and the
// loader must quote dlerror()'s text.
#include "amflow/sdk.hpp"

extern "C" double amflow_symbol_that_no_library_defines(double);

class UsesMissing final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) { s.doc("uses a missing symbol").default_rate(1); }
  void configure() override {}
  void step(amflow::Time now) override {
    v_ = amflow_symbol_that_no_library_defines(now.seconds());
  }

 private:
  double v_ = 0;
};

AMFLOW_PLUGIN(broken_missing_symbol, "1.0.0", amflow::node_type<UsesMissing>("uses_missing"));
