#pragma once
// The denoising network (nets::Unet, torch_nets.hpp) for inference without
// libtorch: the same arithmetic in float32, with every layer's weights
// packed once at load (native_gemm.hpp), every buffer allocated once, and
// the work that does not change within one inference hoisted out of the
// DDIM loop:
//  - the step embedding of each of the sampler's timesteps, and its part of
//    every block's FiLM (film(mish([step(t), cond])) splits into a part of
//    t and a part of the observation): at set_timesteps;
//  - the observation's part of every FiLM: once per inference (set_condition).
// Internal to the plugin; torch_policy.cpp builds it from the loaded network
// and checks it against that network (tests/test_native_unet.cpp).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "amflow/policy/policy_model.hpp"

namespace amflow::policy::native {

/// A parameter by its name in nets::Unet (e.g. "down0a.b0.conv.weight"),
/// with its torch shape. Returns nullptr when the network has no such
/// parameter (an absent skip convolution).
struct Param {
  const float* data = nullptr;
  std::vector<long> shape;
};
using ParamLookup = std::function<Param(const std::string& name)>;

class NativeUnet {
 public:
  /// @throws std::runtime_error when a parameter the config requires is
  /// missing or has another shape (the loader checks this before).
  NativeUnet(const PolicyConfig& c, const ParamLookup& params);
  ~NativeUnet();
  NativeUnet(const NativeUnet&) = delete;
  NativeUnet& operator=(const NativeUnet&) = delete;

  /// The sampler's timesteps and their step embeddings (step_embed_dim
  /// values each, from the network's StepEncoder): precomputes the
  /// timesteps' part of every FiLM.
  void set_timesteps(const std::vector<int>& timesteps, const std::vector<float>& embeddings);
  /// The observation's condition (cond_dim values): precomputes its part of
  /// every FiLM. @note real-time safe.
  void set_condition(const float* global_cond);
  /// The predicted noise for the sample x (horizon x action_dim, row-major)
  /// at the `index`-th timestep of set_timesteps. @note real-time safe.
  void eps(int index, const float* x, float* eps_out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amflow::policy::native
