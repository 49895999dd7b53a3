// The native U-Net (src/native_unet.hpp) against libtorch's modules, the
// independent reference: the same checkpoint, observation and noise give
// the same actions through both backends, within float rounding; and the
// packed kernel against a plain triple loop, in each of its builds.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "amflow/policy/trainer.hpp"
#include "amflow/rng.hpp"
#include "native_gemm.hpp"
#include "tiny_config.hpp"

using namespace amflow;
using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {

using test::unit_normalizer;

struct Observation {
  std::vector<std::uint8_t> img0, img1;
  std::vector<float> lowdim, noise;
};

Observation observation(const PolicyConfig& c, std::uint64_t seed) {
  Rng rng(seed);
  Observation o;
  const std::size_t n = static_cast<std::size_t>(3 * c.image_height * c.image_width);
  for (auto* img : {&o.img0, &o.img1}) {
    img->resize(n);
    for (auto& p : *img) p = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
  }
  o.lowdim.resize(static_cast<std::size_t>(c.obs_horizon * c.lowdim_dim));
  for (float& v : o.lowdim) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  o.noise.resize(static_cast<std::size_t>(c.horizon * c.action_dim));
  for (float& v : o.noise) v = static_cast<float>(rng.normal());
  return o;
}

std::vector<float> run(DiffusionPolicyModel& m, const Observation& o, int steps,
                       DiffusionPolicyModel::Backend b) {
  m.set_backend(b);
  const std::uint8_t* imgs[2] = {o.img0.data(), o.img1.data()};
  std::vector<float> out(o.noise.size());
  m.predict(imgs, o.lowdim.data(), o.noise.data(), steps, out.data());
  return out;
}

// The largest difference of the two backends' actions, in normalised units
// (the network's own scale, [-1, 1] for the data's range).
double max_difference(DiffusionPolicyModel& m, std::uint64_t seed, int steps) {
  const Observation o = observation(m.config(), seed);
  const auto a = run(m, o, steps, DiffusionPolicyModel::Backend::native);
  const auto b = run(m, o, steps, DiffusionPolicyModel::Backend::torch);
  const auto& scale = m.normalizer().action_scale;
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(std::isfinite(a[i])) << i;
    d = std::max(d, std::abs(double(a[i]) - b[i]) * scale[i % scale.size()]);
  }
  return d;
}

// Float rounding: the two backends sum in other orders (and the native
// one's Mish avoids log1p and tanh), ~1e-7 relative per operation; through
// sixteen denoising steps of the committed 4.7M-parameter network the
// actions differed by at most 3e-6 of the normalised range. GroupNorm's
// epsilon 1e-4 instead of 1e-5 already gave 8e-4; a wrong layer or weight
// gives differences of order 1.
constexpr double kTolerance = 5e-5;

}  // namespace

TEST(NativeUnet, TheCommittedCheckpointGivesTorchsActions) {
  const fs::path ckpt =
      fs::path(AMFLOW_SOURCE_DIR) / "plugins/policy_diffusion/checkpoints/handheld_indoor.pt";
  ASSERT_TRUE(fs::exists(ckpt)) << ckpt;
  auto m = DiffusionPolicyModel::load(ckpt.string());
  EXPECT_EQ(m->backend(), DiffusionPolicyModel::Backend::native);
  double worst = 0.0;
  for (int steps : {1, 8, 16})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const double d = max_difference(*m, seed, steps);
      EXPECT_LT(d, kTolerance) << steps << " steps, seed " << seed;
      worst = std::max(worst, d);
    }
  std::cout << "committed checkpoint: largest native - torch difference " << worst
            << " (normalised), kernel " << native::gemm_isa() << "\n";
}

TEST(NativeUnet, OtherShapesGiveTorchsActions) {
  // One, two and four levels; kernels 3 and 5; groups that do not divide
  // every width; an odd horizon split; no keypoints.
  const auto dir = fs::temp_directory_path() / "amflow-tests" / "native_unet";
  fs::create_directories(dir);
  std::vector<PolicyConfig> configs(4);
  configs[0] = test::tiny_config();
  configs[1] = configs[0];
  configs[1].down_dims = {24};
  configs[1].n_groups = 5;  // 24 channels: 4 groups
  configs[2] = configs[0];
  configs[2].horizon = 16;
  configs[2].down_dims = {16, 24, 32, 40};
  configs[2].kernel_size = 5;
  configs[2].keypoints = 6;
  configs[3] = configs[0];
  configs[3].action_dim = 3;
  configs[3].lowdim_dim = 2;
  configs[3].obs_horizon = 1;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const PolicyConfig& c = configs[i];
    std::string why;
    ASSERT_TRUE(c.is_valid(&why)) << i << ": " << why;
    const auto p = dir / ("net" + std::to_string(i) + ".pt");
    save_initial_checkpoint(p.string(), c, unit_normalizer(c.lowdim_dim, c.action_dim), 7 + i);
    auto m = DiffusionPolicyModel::load(p.string());
    for (int steps : {1, 5})
      EXPECT_LT(max_difference(*m, 100 + i, steps), kTolerance) << "config " << i;
  }
}

TEST(NativeUnet, PackedKernelEqualsAPlainProductInEachBuild) {
  std::vector<std::pair<const char*, native::detail::GemmFn>> builds{
      {"generic", native::detail::gemm_generic()}};
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    builds.emplace_back("avx2+fma", native::detail::gemm_avx2());
  Rng rng(5);
  for (const auto& [isa, fn] : builds)
    for (const auto& [rows, cols, n] : std::vector<std::tuple<int, int, int>>{
             {1, 1, 1}, {8, 5, 16}, {13, 7, 3}, {70, 33, 9}, {256, 1280, 4}, {3, 64, 17}}) {
      std::vector<float> w(static_cast<std::size_t>(rows) * cols),
          x(static_cast<std::size_t>(cols) * n), b(static_cast<std::size_t>(rows)),
          y(static_cast<std::size_t>(rows) * n, -1.0f);
      for (float& v : w) v = static_cast<float>(rng.normal());
      for (float& v : x) v = static_cast<float>(rng.normal());
      for (float& v : b) v = static_cast<float>(rng.normal());
      const auto packed = native::pack_rows(w.data(), rows, cols);
      fn(packed.data(), b.data(), rows, cols, x.data(), n, y.data());
      double worst = 0.0;
      for (int r = 0; r < rows; ++r)
        for (int t = 0; t < n; ++t) {
          double s = b[static_cast<std::size_t>(r)], mag = std::abs(s);
          for (int k = 0; k < cols; ++k) {
            const double p = double(w[static_cast<std::size_t>(r) * cols + k]) *
                             x[static_cast<std::size_t>(k) * n + t];
            s += p;
            mag += std::abs(p);
          }
          worst = std::max(worst, std::abs(s - y[static_cast<std::size_t>(r) * n + t]) / mag);
        }
      EXPECT_LT(worst, 1e-6) << isa << " " << rows << "x" << cols << "x" << n;
    }
}
