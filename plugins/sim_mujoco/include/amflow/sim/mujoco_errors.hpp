#pragma once
/// @file
/// MuJoCo's fatal errors as exceptions. Without a handler, `mju_error`
/// prints "Press Enter to exit", waits for a key on standard input and
/// ends the process: no error for the caller, no run folder, and a hang for
/// a run whose standard input is a terminal.

#include <stdexcept>

namespace amflow::sim {

/// A fatal MuJoCo error (`mju_error`), its message prefixed "MuJoCo: ".
struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Makes every later `mju_error` of this process throw MujocoError (the
/// handler MuJoCo's own Python bindings install too: unwinding through
/// libmujoco's frames is supported, it has unwind tables; whatever MuJoCo
/// was building at the time is lost). Idempotent and thread-safe; the
/// simulator and the camera renderer call it before using MuJoCo.
void throw_on_mujoco_errors();

}  // namespace amflow::sim
