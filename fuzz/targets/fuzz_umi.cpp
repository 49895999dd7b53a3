// UMI's zarr replay buffers (amflow/policy/umi_import.hpp): the input bytes
// are a zipped store, as UMI releases its datasets (libzip, then zarr's
// metadata JSON, Blosc or zlib chunks and JPEG-XL images). libzip, Blosc and
// libjxl are Debian's, not instrumented: a crash inside them shows in the
// stack trace.
#include <cstdint>
#include <stdexcept>

#include "amflow/policy/umi_import.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = amflow::fuzz::write_file("store.zarr.zip", amflow::fuzz::as_text(data, size));
  amflow::policy::UmiImportOptions o;
  o.height = o.width = 16;  // the resize runs, on small images
  o.every = 2;
  try {
    amflow::policy::read_umi_store(p.string(), o, [](amflow::policy::Demo&& d) {
      d.check();  // what it hands over is consistent
    });
  } catch (const std::runtime_error&) {
    // the documented way to fail
  }
  return 0;
}
