// The checkpoint reader: DiffusionPolicyModel::load on a libtorch archive
// (the input bytes are the file). libtorch is Debian's, not instrumented.
#include <cstdint>
#include <stdexcept>

#include "amflow/policy/policy_model.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = amflow::fuzz::write_file("policy.pt", amflow::fuzz::as_text(data, size));
  try {
    const auto m = amflow::policy::DiffusionPolicyModel::load(p.string());
    std::string why;
    if (!m->config().is_valid(&why)) __builtin_trap();  // load promises a valid config
  } catch (const std::runtime_error&) {
    // the documented way to fail
  }
  return 0;
}
