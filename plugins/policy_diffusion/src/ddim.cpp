#include "amflow/policy/ddim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace amflow::policy {

NoiseSchedule::NoiseSchedule(const NoiseScheduleConfig& c) : c_(c) {
  if (c.num_train_timesteps < 1) throw std::invalid_argument("num_train_timesteps must be >= 1");
  const int T = c.num_train_timesteps;
  // The betas are computed in double (Python floats) and then stored as
  // float32, like diffusers' betas_for_alpha_bar + torch.tensor(float32).
  auto abar = [](double s) {
    const double v = std::cos((s + 0.008) / 1.008 * M_PI / 2.0);
    return v * v;
  };
  betas_.resize(static_cast<std::size_t>(T));
  alphas_cumprod_.resize(static_cast<std::size_t>(T));
  float acc = 1.0f;
  for (int i = 0; i < T; ++i) {
    const double b = std::min(
        1.0 - abar(static_cast<double>(i + 1) / T) / abar(static_cast<double>(i) / T), c.max_beta);
    betas_[static_cast<std::size_t>(i)] = static_cast<float>(b);
    const float alpha = 1.0f - betas_[static_cast<std::size_t>(i)];
    acc *= alpha;  // float32 accumulation, as torch.cumprod on float32
    alphas_cumprod_[static_cast<std::size_t>(i)] = acc;
  }
}

void NoiseSchedule::add_noise(const float* x0, const float* noise, int t, float* x_t,
                              std::size_t n) const {
  const float ab = alphas_cumprod_.at(static_cast<std::size_t>(t));
  const float a = std::sqrt(ab), b = std::sqrt(1.0f - ab);
  for (std::size_t i = 0; i < n; ++i) x_t[i] = a * x0[i] + b * noise[i];
}

void DdimSampler::set_timesteps(int n) {
  const int T = s_.config().num_train_timesteps;
  if (n < 1 || n > T)
    throw std::invalid_argument("DDIM steps must be in [1, " + std::to_string(T) + "], got " +
                                std::to_string(n));
  step_ratio_ = T / n;
  timesteps_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    timesteps_[static_cast<std::size_t>(i)] = (n - 1 - i) * step_ratio_ + s_.config().steps_offset;
}

void DdimSampler::step(const float* eps, int t, float* x, std::size_t n) const {
  const auto& ac = s_.alphas_cumprod();
  const int prev = t - step_ratio_;
  const float alpha_t = ac.at(static_cast<std::size_t>(t));
  const float alpha_prev = prev >= 0 ? ac[static_cast<std::size_t>(prev)]
                                     : (s_.config().set_alpha_to_one ? 1.0f : ac[0]);
  const float beta_t = 1.0f - alpha_t;
  const float sa = std::sqrt(alpha_t), sb = std::sqrt(beta_t);
  const float sp = std::sqrt(alpha_prev), dir = std::sqrt(1.0f - alpha_prev);
  const float r = static_cast<float>(s_.config().clip_sample_range);
  for (std::size_t i = 0; i < n; ++i) {
    float x0 = (x[i] - sb * eps[i]) / sa;
    if (s_.config().clip_sample) x0 = std::clamp(x0, -r, r);
    x[i] = sp * x0 + dir * eps[i];  // eta = 0: no noise term
  }
}

}  // namespace amflow::policy
