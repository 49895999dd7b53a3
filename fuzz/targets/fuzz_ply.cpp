// The LiDAR scan reader (amflow/lio/scan_io.hpp): binary little-endian PLY.
#include <cstdint>
#include <stdexcept>

#include "amflow/lio/scan_io.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = amflow::fuzz::write_file("scan.ply", amflow::fuzz::as_text(data, size));
  try {
    const auto pts = amflow::lio::read_ply(p);
    // Every point came from the file: 12 bytes at least per point.
    if (pts.size() * 12 > size) __builtin_trap();
  } catch (const std::runtime_error&) {
    // the documented way to fail (std::invalid_argument etc. are crashes here)
  }
  return 0;
}
