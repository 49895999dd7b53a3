// The AVX2 + FMA build of the kernel (compiled with -mavx2 -mfma; called
// only on CPUs that have both, see native_gemm.cpp).
#include "native_gemm.hpp"
#include "native_gemm_impl.inc"

namespace amflow::policy::native::detail {
GemmFn gemm_avx2() { return &gemm_impl; }
}  // namespace amflow::policy::native::detail
