// A healthy plugin whose command table has a future layout version. Its node
// type loads; its commands are refused by reading the table only, without
// calling the command.
#include <stdexcept>

#include "amflow/command.hpp"
#include "amflow/sdk.hpp"

namespace {

class Idle final : public amflow::Node {
 public:
  static void describe(amflow::NodeSpec& s) { s.doc("Does nothing.").default_rate(1); }
  void configure() override {}
  void step(amflow::Time) override {}
};

int must_not_run(int, char**) { throw std::runtime_error("a refused command must not run"); }

constexpr amflow::CommandInfo kCommands[] = {{"future-command", "from a later SDK", &must_not_run}};

}  // namespace

AMFLOW_PLUGIN(broken_command_table, "1.0.0", amflow::node_type<Idle>("command_table_idle"));

extern "C" AMFLOW_EXPORT const amflow::CommandTable amflow_plugin_commands;
extern "C" AMFLOW_EXPORT const amflow::CommandTable amflow_plugin_commands = {
    amflow::kCommandTableMagic, 99u, 1, kCommands};
