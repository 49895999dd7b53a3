#pragma once
// The one kernel of the native U-Net (native_unet.hpp): a matrix product
// whose left factor (a layer's weights) was packed once, at load.
// Two builds of the same source (native_gemm_impl.inc): one for CPUs with
// AVX2 and FMA, one for any x86-64 (SSE2); gemm() picks at first use.
#include <cstddef>
#include <vector>

namespace amflow::policy::native {

/// Output channels per packed panel (one AVX2 register of floats).
inline constexpr int kPanel = 8;

/// W [rows][cols] row-major, packed as ceil(rows / 8) panels of
/// [cols][8] (column-interleaved, rows past the end zero).
std::vector<float> pack_rows(const float* w, int rows, int cols);

/// y[r][t] = bias[r] + sum_k W[r][k] x[k][t], for r < rows, t < n; x is
/// [cols][n] row-major, y [rows][n] row-major; `packed` from pack_rows.
/// @note real-time safe (no allocation).
void gemm(const float* packed, const float* bias, int rows, int cols, const float* x, int n,
          float* y);

/// Which build gemm() runs: "avx2+fma" or "generic".
const char* gemm_isa();

namespace detail {
using GemmFn = void (*)(const float*, const float*, int, int, const float*, int, float*);
GemmFn gemm_avx2();
GemmFn gemm_generic();
}  // namespace detail

}  // namespace amflow::policy::native
