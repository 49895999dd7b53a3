// provenance's /proc/cpuinfo parser (parse_cpuinfo): the text is the kernel's,
// but a run folder's provenance is compared across machines, and the parser
// must survive any kernel's (or container's) idea of the format.
#include <cstdint>

#include "amflow/framework/provenance.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const amflow::CpuInfo c = amflow::parse_cpuinfo(amflow::fuzz::as_text(data, size));
  // Its documented contract: a model name always, never a negative count.
  if (c.model.empty() || c.logical_cpus < 0) __builtin_trap();
  return 0;
}
