// The schedule and sampler against Hugging Face diffusers' values (computed
// with diffusers' formulas in float32, as Diffusion Policy configures them)
// and against the DDIM identity on exactly predicted noise.
#include <gtest/gtest.h>

#include <cmath>

#include "amflow/policy/ddim.hpp"

using namespace amflow::policy;

TEST(NoiseSchedule, MatchesDiffusersSquaredCosCapV2InFloat32) {
  const NoiseSchedule s;
  ASSERT_EQ(s.alphas_cumprod().size(), 100u);
  // Reference values (float32) of DDPMScheduler(num_train_timesteps=100,
  // beta_schedule="squaredcos_cap_v2").
  EXPECT_EQ(s.alphas_cumprod()[50], 0.47826442f);
  EXPECT_EQ(s.betas()[0], 0.0006312816f);
  EXPECT_EQ(s.betas()[99], 0.999f);  // capped at max_beta
  EXPECT_NEAR(s.alphas_cumprod()[0], 0.9993687f, 1e-7);
  EXPECT_NEAR(s.alphas_cumprod()[84], 0.05365923f, 2e-7);
  for (std::size_t i = 1; i < 100; ++i) EXPECT_LT(s.alphas_cumprod()[i], s.alphas_cumprod()[i - 1]);
}

TEST(DdimSampler, LeadingSpacingVisitsTheDiffusersTimesteps) {
  const NoiseSchedule s;
  DdimSampler d(s);
  d.set_timesteps(8);
  EXPECT_EQ(d.timesteps(), (std::vector<int>{84, 72, 60, 48, 36, 24, 12, 0}));
  d.set_timesteps(16);
  EXPECT_EQ(d.timesteps().front(), 90);  // step ratio 6
  EXPECT_EQ(d.timesteps().back(), 0);
  EXPECT_THROW(d.set_timesteps(0), std::invalid_argument);
  EXPECT_THROW(d.set_timesteps(101), std::invalid_argument);
}

TEST(DdimSampler, ExactNoiseRecoversTheSampleAlongTheDeterministicPath) {
  // With the true noise, each DDIM step lands exactly on
  // sqrt(abar_prev) x0 + sqrt(1 - abar_prev) eps, and the last on x0.
  const NoiseSchedule s;
  DdimSampler d(s);
  d.set_timesteps(8);
  const std::vector<float> x0 = {0.3f, -0.7f, 0.95f, 0.0f};
  const std::vector<float> eps = {1.2f, -0.4f, 0.1f, -2.0f};
  std::vector<float> x(4);
  s.add_noise(x0.data(), eps.data(), 84, x.data(), 4);
  for (std::size_t k = 0; k < d.timesteps().size(); ++k) {
    const int t = d.timesteps()[k];
    d.step(eps.data(), t, x.data(), 4);
    const int prev = t - 12;
    const double ab = prev >= 0 ? s.alphas_cumprod()[static_cast<std::size_t>(prev)] : 1.0;
    for (std::size_t i = 0; i < 4; ++i)
      EXPECT_NEAR(x[i], std::sqrt(ab) * x0[i] + std::sqrt(1 - ab) * eps[i], 2e-5) << "t = " << t;
  }
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(x[i], x0[i], 1e-5);
}

TEST(DdimSampler, ClipsThePredictedSampleToTheRange) {
  const NoiseSchedule s;
  DdimSampler d(s);
  d.set_timesteps(8);
  // x_t far outside what any x0 in [-1, 1] can produce with eps = 0: the
  // prediction x0 = x_t / sqrt(abar_t) is clipped to 1.
  std::vector<float> x = {50.0f}, eps = {0.0f};
  d.step(eps.data(), 12, x.data(), 1);
  EXPECT_NEAR(x[0], std::sqrt(s.alphas_cumprod()[0]), 1e-6);
}
