#pragma once
// The model tests' and the native U-Net tests' common configuration: a
// small network that trains in seconds, and a normaliser that does nothing.
#include "amflow/policy/policy_model.hpp"

namespace amflow::policy::test {

inline PolicyConfig tiny_config() {
  PolicyConfig c;
  c.horizon = 8;
  c.action_steps = 4;
  c.image_height = c.image_width = 16;
  c.crop = 14;
  c.encoder_channels = {4, 8, 8, 8};
  c.image_feature_dim = 8;
  c.down_dims = {32, 64};
  c.kernel_size = 3;
  c.n_groups = 4;
  c.step_embed_dim = 16;
  return c;
}

/// Identity normalisation: scale 1, offset 0.
inline Normalizer unit_normalizer(int lowdim, int action) {
  Normalizer n;
  n.lowdim_scale.assign(static_cast<std::size_t>(lowdim), 1.0f);
  n.lowdim_offset.assign(static_cast<std::size_t>(lowdim), 0.0f);
  n.action_scale.assign(static_cast<std::size_t>(action), 1.0f);
  n.action_offset.assign(static_cast<std::size_t>(action), 0.0f);
  return n;
}

}  // namespace amflow::policy::test
