#pragma once
/// @file
/// The diffusion noise schedule and the DDIM sampler of Diffusion Policy,
/// bit-compatible with Hugging Face diffusers' DDPMScheduler / DDIMScheduler
/// configured as Diffusion Policy does: beta_schedule "squaredcos_cap_v2",
/// prediction_type "epsilon", clip_sample true (range 1), set_alpha_to_one
/// true, steps_offset 0, "leading" timestep spacing, eta 0. Arithmetic in
/// float32 like torch, so that a checkpoint trained in either samples the same.

#include <cstddef>
#include <string>
#include <vector>

namespace amflow::policy {

struct NoiseScheduleConfig {
  int num_train_timesteps = 100;
  double max_beta = 0.999;
  bool clip_sample = true;
  double clip_sample_range = 1.0;
  bool set_alpha_to_one = true;
  int steps_offset = 0;
};

/// betas, alphas and their cumulative products for the training timesteps.
class NoiseSchedule {
 public:
  /// @throws std::invalid_argument for num_train_timesteps < 1.
  explicit NoiseSchedule(const NoiseScheduleConfig& c = {});
  const NoiseScheduleConfig& config() const { return c_; }
  /// beta_t = min(1 - abar((t+1)/T) / abar(t/T), max_beta) with the cosine
  /// abar(s) = cos((s + 0.008) / 1.008 * pi / 2)^2 (Nichol & Dhariwal 2021).
  const std::vector<float>& betas() const { return betas_; }
  /// prod_{i <= t} (1 - beta_i), accumulated in float32 like torch.cumprod.
  const std::vector<float>& alphas_cumprod() const { return alphas_cumprod_; }

  /// Forward diffusion (training): x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) noise.
  void add_noise(const float* x0, const float* noise, int t, float* x_t, std::size_t n) const;

 private:
  NoiseScheduleConfig c_;
  std::vector<float> betas_, alphas_cumprod_;
};

/// DDIM sampling on a NoiseSchedule.
class DdimSampler {
 public:
  explicit DdimSampler(const NoiseSchedule& schedule) : s_(schedule) {}
  /// Inference timesteps with "leading" spacing: step_ratio = T / n (integer
  /// division), timesteps = (0, 1, ..., n-1) * step_ratio reversed, plus
  /// steps_offset. @throws std::invalid_argument unless 1 <= n <= T.
  void set_timesteps(int n);
  const std::vector<int>& timesteps() const { return timesteps_; }
  /// One deterministic (eta = 0) step from timestep t, given the predicted
  /// noise: x <- x_{t - step_ratio}. In place; `x` and `eps` have n values.
  /// @note real-time safe.
  void step(const float* eps, int t, float* x, std::size_t n) const;

 private:
  const NoiseSchedule& s_;
  std::vector<int> timesteps_;
  int step_ratio_ = 1;
};

}  // namespace amflow::policy
