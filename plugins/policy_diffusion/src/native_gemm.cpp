#include "native_gemm.hpp"

namespace amflow::policy::native {

std::vector<float> pack_rows(const float* w, int rows, int cols) {
  const int panels = (rows + kPanel - 1) / kPanel;
  std::vector<float> p(static_cast<std::size_t>(panels) * cols * kPanel, 0.0f);
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k)
      p[(static_cast<std::size_t>(r / kPanel) * cols + k) * kPanel + r % kPanel] =
          w[static_cast<std::size_t>(r) * cols + k];
  return p;
}

namespace {
struct Chosen {
  detail::GemmFn fn;
  const char* isa;
  Chosen() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
      fn = detail::gemm_avx2();
      isa = "avx2+fma";
      return;
    }
#endif
    fn = detail::gemm_generic();
    isa = "generic";
  }
};
const Chosen& chosen() {
  static const Chosen c;
  return c;
}
}  // namespace

void gemm(const float* packed, const float* bias, int rows, int cols, const float* x, int n,
          float* y) {
  chosen().fn(packed, bias, rows, cols, x, n, y);
}

const char* gemm_isa() { return chosen().isa; }

}  // namespace amflow::policy::native
