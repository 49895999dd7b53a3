// Writes the checkpoints test_policy_node uses, in its own process: a process
// that links libtorch directly also links Debian's libGL (through torch's
// dependencies), whose GL symbols then shadow OSMesa's and break MuJoCo's
// offscreen camera. The engine loads plugins with dlopen (RTLD_LOCAL), so
// `amflow` itself is not affected.
//   make_test_checkpoints DIR  ->  DIR/{good,action7,lowdim9}.pt
#include <cstdio>
#include <string>

#include "amflow/policy/policy_model.hpp"

using namespace amflow::policy;

namespace {
PolicyConfig small_config() {
  PolicyConfig c;  // production input/output shapes, small network
  c.encoder_channels = {8, 8, 8, 8};
  c.image_feature_dim = 8;
  c.down_dims = {16, 32};
  c.n_groups = 4;
  c.step_embed_dim = 16;
  return c;
}
Normalizer normalizer(int lowdim, int action) {
  Normalizer n;
  std::vector<float> lo(static_cast<std::size_t>(action), -0.05f),
      hi(static_cast<std::size_t>(action), 0.05f);
  Normalizer::limits(lo, hi, n.action_scale, n.action_offset);
  n.lowdim_scale.assign(static_cast<std::size_t>(lowdim), 1.0f);
  n.lowdim_offset.assign(static_cast<std::size_t>(lowdim), 0.0f);
  return n;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_test_checkpoints DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  save_initial_checkpoint(dir + "/good.pt", small_config(), normalizer(10, 10), 2);
  PolicyConfig c7 = small_config();
  c7.action_dim = 7;
  save_initial_checkpoint(dir + "/action7.pt", c7, normalizer(10, 7), 2);
  save_initial_checkpoint(dir + "/lowdim9.pt", small_config(), normalizer(9, 10), 2);
  return 0;
}
