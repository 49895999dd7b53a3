#include "amflow/sim/mujoco_errors.hpp"

#include <mujoco/mujoco.h>

#include <mutex>
#include <string>

namespace amflow::sim {

namespace {
[[noreturn]] void throw_error(const char* msg) {
  throw MujocoError(std::string("MuJoCo: ") + (msg ? msg : "(no message)"));
}
}  // namespace

void throw_on_mujoco_errors() {
  static std::once_flag once;
  std::call_once(once, [] { mju_user_error = &throw_error; });
}

}  // namespace amflow::sim
