// Included by native_gemm_avx2.cpp and native_gemm_generic.cpp, each
// compiled with its own target flags: GCC's vector extensions become AVX2
// FMAs in one and pairs of SSE2 operations in the other.
//
// The activations are narrow (a U-Net level has 4 to 16 time samples) and
// the weights wide (up to 256 x 2560): every output panel of 8 channels
// keeps up to 8 time samples' sums in registers while it streams its packed
// weights once, so no operand is copied per call (OpenBLAS packed the
// weights again on every call: most of libtorch's time in these layers).
#include <cstring>

namespace {

typedef float v8 __attribute__((vector_size(32)));

template <int NT>
inline void panel(const float* wp, int cols, const float* x, int n, int t0, float* out) {
  v8 acc[NT];
  for (int t = 0; t < NT; ++t) acc[t] = v8{0, 0, 0, 0, 0, 0, 0, 0};
  const float* xr = x + t0;
  for (int k = 0; k < cols; ++k, wp += 8, xr += n) {
    v8 w;
    std::memcpy(&w, wp, sizeof w);
    for (int t = 0; t < NT; ++t) acc[t] += w * xr[t];
  }
  for (int t = 0; t < NT; ++t) std::memcpy(out + 8 * t, &acc[t], sizeof(v8));
}

void gemm_impl(const float* packed, const float* bias, int rows, int cols, const float* x, int n,
               float* y) {
  float out[8 * 8];
  const int panels = (rows + 7) / 8;
  for (int p = 0; p < panels; ++p) {
    const float* wp = packed + static_cast<std::size_t>(p) * cols * 8;
    const int r0 = 8 * p, nr = rows - r0 < 8 ? rows - r0 : 8;
    for (int t0 = 0; t0 < n; t0 += 8) {
      const int nt = n - t0 < 8 ? n - t0 : 8;
      switch (nt) {
        case 1:
          panel<1>(wp, cols, x, n, t0, out);
          break;
        case 2:
          panel<2>(wp, cols, x, n, t0, out);
          break;
        case 3:
          panel<3>(wp, cols, x, n, t0, out);
          break;
        case 4:
          panel<4>(wp, cols, x, n, t0, out);
          break;
        case 5:
          panel<5>(wp, cols, x, n, t0, out);
          break;
        case 6:
          panel<6>(wp, cols, x, n, t0, out);
          break;
        case 7:
          panel<7>(wp, cols, x, n, t0, out);
          break;
        default:
          panel<8>(wp, cols, x, n, t0, out);
          break;
      }
      for (int r = 0; r < nr; ++r) {
        float* yr = y + static_cast<std::size_t>(r0 + r) * n + t0;
        const float b = bias ? bias[r0 + r] : 0.0f;
        for (int t = 0; t < nt; ++t) yr[t] = out[8 * t + r] + b;
      }
    }
  }
}

}  // namespace
