// The point cloud reader (amflow/cloud/cloud_io.hpp, PCL's PCD and PLY
// parsers in a child process): the input bytes are the file, a .ply if they
// start with "ply", else a .pcd. PCL is Debian's, not instrumented, and
// parses in the child, so the fuzzer steers by the parent's side alone;
// what it checks is that no input crashes or hangs the caller, that errors
// are std::runtime_error, and that what comes back is consistent and
// survives write_cloud and read_cloud unchanged.
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "amflow/cloud/cloud_io.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace c = amflow::cloud;
  const bool ply = size >= 3 && std::memcmp(data, "ply", 3) == 0;
  const auto p =
      amflow::fuzz::write_file(ply ? "in.ply" : "in.pcd", amflow::fuzz::as_text(data, size));
  c::Cloud a;
  try {
    a = c::read_cloud(p);
  } catch (const std::runtime_error&) {
    return 0;  // the documented way to fail (anything else is a crash here)
  }
  if (!a.intensity.empty() && a.intensity.size() != a.points.size()) __builtin_trap();
  if (a.points.size() > 100000) return 0;  // a round trip that large is slow, not interesting
  // What was read writes and reads back bit for bit (NaN included).
  const auto q = amflow::fuzz::scratch_dir() / "back.pcd";
  c::write_cloud(q, a);
  const c::Cloud b = c::read_cloud(q);
  if (b.points.size() != a.points.size() || b.intensity.size() != a.intensity.size())
    __builtin_trap();
  if (!a.points.empty() &&
      std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) != 0)
    __builtin_trap();
  if (!a.intensity.empty() &&
      std::memcmp(a.intensity.data(), b.intensity.data(), a.intensity.size() * sizeof(float)) != 0)
    __builtin_trap();
  return 0;
}
