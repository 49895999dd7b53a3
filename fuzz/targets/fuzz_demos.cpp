// The demonstration reader (amflow/policy/dataset.hpp, HDF5): the input
// bytes are the file. libhdf5 is Debian's, not instrumented: a crash inside
// it shows in the stack trace (docs/reliability.md says what we do about it).
#include <cstdint>
#include <stdexcept>

#include "amflow/policy/dataset.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = amflow::fuzz::write_file("demos.hdf5", amflow::fuzz::as_text(data, size));
  try {
    amflow::policy::DatasetInfo info;
    const auto demos = amflow::policy::read_demos(p.string(), &info);
    for (const auto& d : demos) d.check();  // what it returns is consistent
  } catch (const std::runtime_error&) {
    // the documented way to fail
  }
  return 0;
}
