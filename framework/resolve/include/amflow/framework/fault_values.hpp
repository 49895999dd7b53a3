#pragma once
// Faults that change a message's values (noise, spike, nonfinite, degrade,
// black) and freeze's restamp: they need the message's C++ type, so they
// work on the framework's standard messages (amflow.msgs.*) only. Each
// returns a changed copy: the producer's message is shared with the other
// consumers and must never change.

#include <memory>
#include <string>

#include "amflow/framework/pipeline.hpp"
#include "amflow/message.hpp"
#include "amflow/rng.hpp"

namespace amflow::detail {

/// Whether `kind` (a value kind, or kFreeze with restamp) works on messages
/// of `type`; if not, `why` says so, naming the type and what works.
bool value_fault_supported(FaultKind kind, bool restamp, const MessageType& type, std::string& why);

/// A changed copy of `msg` (of `type`, which value_fault_supported accepted)
/// after fault `f`; `action` receives what was done ("spike p[2] +3").
std::shared_ptr<const void> apply_value_fault(const FaultConfig& f, const MessageType& type,
                                              const void* msg, Rng& rng, std::string& action);

/// A copy of `msg` with stamp `t` (freeze with restamp).
std::shared_ptr<const void> restamped(const MessageType& type, const void* msg, Time t);

}  // namespace amflow::detail
