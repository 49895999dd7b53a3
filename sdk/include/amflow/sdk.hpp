#pragma once
/// @file
/// Everything a plugin author needs: nodes, ports, parameters, messages, the
/// export macro.
#include "amflow/msgs/all.hpp"
#include "amflow/node.hpp"
#include "amflow/plugin.hpp"
