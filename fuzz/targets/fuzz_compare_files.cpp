// A comparison folder's files, which `amflow compare --resume DIR` and
// `--summary-only` read back (a user may hand us a folder from elsewhere, or
// one a crashed run left half-written): plan.json (read_plan) and a run's
// status.json (read_status). The input is plan.json, then optionally a line
// "#----" and status.json.
#include <cstdint>
#include <string>

#include "../../framework/compare/src/compare_internal.hpp"
#include "fuzz_util.hpp"

using namespace amflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = fuzz::split_parts(fuzz::as_text(data, size), "#----");
  const auto dir = fuzz::scratch_dir() / "cmp";
  fuzz::write_file("cmp/plan.json", parts[0]);
  try {
    const cmp::Plan p = cmp::read_plan(dir);
    // An accepted plan names folders inside the comparison and a job list
    // that fits in memory (list_jobs makes variants x seeds of them).
    for (const auto& v : p.variants)
      if (v.name.empty() || v.name == "." || v.name == ".." ||
          v.name.find('/') != std::string::npos)
        __builtin_trap();
    if (p.nseeds < 1 || p.nseeds > 1000000 || p.seed0 + p.nseeds < p.seed0) __builtin_trap();
  } catch (const ConfigurationError& e) {
    (void)e.what();  // the documented way to fail
  }
  cmp::Job j;
  j.dir = fuzz::scratch_dir() / "run";
  fuzz::write_file("run/status.json", parts.size() > 1 ? parts[1] : "");
  // Unreadable means "no status" (the run is repeated): false, never a throw.
  if (cmp::read_status(j) != j.has_status) __builtin_trap();
  return 0;
}
