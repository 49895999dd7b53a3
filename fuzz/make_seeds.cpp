// Writes the binary seeds of fuzz/corpus/ with amflow's own writers: a demo
// file of two tiny demos (append_demo), a checkpoint of a tiny policy
// (save_initial_checkpoint), a three-point PLY written byte by byte, and
// binary PCD and PLY clouds by write_cloud (when built with PCL). Run by
// `scripts/fuzz.sh seeds`; the outputs are committed (a few KB each).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#ifdef AMFLOW_HAVE_CLOUD_IO
#include "amflow/cloud/cloud_io.hpp"
#endif
#include "amflow/policy/dataset.hpp"
#include "amflow/policy/policy_model.hpp"

using namespace amflow::policy;
namespace fs = std::filesystem;

namespace {

Demo tiny_demo(std::uint64_t seed, int T) {
  Demo d;
  d.height = d.width = 2;
  d.rgb.assign(static_cast<std::size_t>(T) * 2 * 2 * 3, 128);
  d.eef_pos.assign(3 * T, 0.5f);
  d.eef_rot6d.clear();
  for (int t = 0; t < T; ++t) d.eef_rot6d.insert(d.eef_rot6d.end(), {1, 0, 0, 0, 1, 0});
  d.gripper_width.assign(T, 0.04f);
  for (int t = 0; t < T; ++t) d.timestamp.push_back(0.1 * t);
  for (int t = 0; t < T; ++t) d.actions.insert(d.actions.end(), {0.25f, 0.25f, 0.25f, 1, 0, 0, 0, 1, 0, 0.04f});
  d.seed = seed;
  d.success = seed % 2;
  return d;
}

void write_ply(const fs::path& p) {
  std::ofstream f(p, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
       "property float x\nproperty float y\nproperty float z\nproperty float intensity\n"
       "end_header\n";
  const float v[12] = {1, 2, 3, 0.5f, -1, 0, 2, 1, 0.25f, 4, -2, 0};
  f.write(reinterpret_cast<const char*>(v), sizeof v);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR (fuzz/corpus)\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out / "fuzz_demos");
  const fs::path demos = out / "fuzz_demos" / "two_tiny_demos.hdf5";
  fs::remove(demos);
  append_demo(demos.string(), tiny_demo(1, 2));
  append_demo(demos.string(), tiny_demo(2, 3));

  fs::create_directories(out / "fuzz_checkpoint");
  PolicyConfig c;
  c.obs_horizon = 1;
  c.horizon = 4;
  c.action_steps = 2;
  c.image_height = c.image_width = c.crop = 8;
  c.encoder_channels = {2};
  c.image_feature_dim = 2;
  c.down_dims = {4};
  c.kernel_size = 3;
  c.n_groups = 1;
  c.step_embed_dim = 4;
  c.num_train_timesteps = 4;
  Normalizer n;
  n.lowdim_scale.assign(c.lowdim_dim, 1.0f);
  n.lowdim_offset.assign(c.lowdim_dim, 0.0f);
  n.action_scale.assign(c.action_dim, 2.0f);
  n.action_offset.assign(c.action_dim, 0.0f);
  n.action_constant.assign(c.action_dim, 0.0f);
  save_initial_checkpoint((out / "fuzz_checkpoint" / "tiny_policy.pt").string(), c, n, 7);

  fs::create_directories(out / "fuzz_policy_config");
  {
    // First byte 0: the checkpoint's config text.
    std::ofstream f(out / "fuzz_policy_config" / "tiny_policy_config.txt", std::ios::binary);
    f << '\0' << c.to_text();
  }
  fs::create_directories(out / "fuzz_cloud");
  write_ply(out / "fuzz_cloud" / "three_points.ply");
#ifdef AMFLOW_HAVE_CLOUD_IO
  {
    amflow::cloud::Cloud c3;
    c3.points = {{1, 2, 3}, {-1, 0, 2}, {0.25f, 4, -2}};
    amflow::cloud::write_cloud(out / "fuzz_cloud" / "three_points_binary.pcd", c3);
    c3.intensity = {0.5f, 1, 0};
    amflow::cloud::write_cloud(out / "fuzz_cloud" / "three_points_intensity_binary.pcd", c3);
    amflow::cloud::write_cloud(out / "fuzz_cloud" / "three_points_pcl_binary.ply", c3);
  }
#endif
  return 0;
}
