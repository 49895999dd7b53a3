// The baseline x86-64 (SSE2) build of the kernel.
#include "native_gemm.hpp"
#include "native_gemm_impl.inc"

namespace amflow::policy::native::detail {
GemmFn gemm_generic() { return &gemm_impl; }
}  // namespace amflow::policy::native::detail
