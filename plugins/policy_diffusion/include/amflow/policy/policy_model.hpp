#pragma once
/// @file
/// The Diffusion Policy network and its checkpoint, behind an interface
/// without libtorch (only src/torch_*.cpp include torch: ~13 s per file).
///
/// Network (Chi et al., "Diffusion Policy", CNN variant): a ConditionalUnet1D
/// over the action chunk [horizon, action_dim], conditioned by FiLM on the
/// diffusion-step embedding concatenated with the observation features; the
/// observation features are, per observation step, a small CNN image encoder
/// (GroupNorm, Mish, spatial soft-argmax; trained from scratch, random crop
/// when training, centre crop otherwise) and the normalised low-dimensional
/// UMI-relative pose and gripper rows (representation.hpp).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace amflow::policy {

/// What a checkpoint was built for: architecture and representation. Stored
/// in the checkpoint; a policy is only usable with inputs that match it.
struct PolicyConfig {
  int obs_horizon = 2;                      ///< observation steps (oldest first)
  int horizon = 16;                         ///< predicted actions
  int action_steps = 8;                     ///< actions executed per inference
  int action_dim = 10;                      ///< pos (3), rot6d (6), gripper width (1), relative
  int lowdim_dim = 10;                      ///< same layout, per observation step
  int image_height = 96, image_width = 96;  ///< input image, pixels (RGB8)
  int crop = 88;                            ///< square crop fed to the encoder, pixels
  std::vector<int> encoder_channels{16, 32, 64, 64};  ///< 3x3 convs; the first three stride 2
  /// Spatial soft-argmax on this many keypoint maps from a 1x1 convolution,
  /// with a learnt softmax temperature (robomimic's SpatialSoftmax); 0: on
  /// the last convolution's channels, temperature 1.
  int keypoints = 0;
  int image_feature_dim = 64;
  std::vector<int> down_dims{64, 128, 256};  ///< U-Net channels per level
  int kernel_size = 5;
  int n_groups = 8;         ///< GroupNorm groups
  int step_embed_dim = 64;  ///< diffusion-step embedding
  int num_train_timesteps = 100;
  double action_dt = 0.1;  ///< s between successive actions (the dataset's rate)

  /// Global conditioning size: obs_horizon * (image_feature_dim + lowdim_dim).
  int cond_dim() const { return obs_horizon * (image_feature_dim + lowdim_dim); }
  /// True if usable; else `why` says which field is wrong.
  bool is_valid(std::string* why) const;
  /// "key value" lines; from_text throws std::runtime_error naming the key.
  std::string to_text() const;
  static PolicyConfig from_text(const std::string& text);
};

/// Limits normalisation to [-1, 1] per dimension: x_n = x * scale + offset.
/// A dimension whose range is below 1e-4 gets scale 1 and maps its value to 0.
struct Normalizer {
  std::vector<float> lowdim_scale, lowdim_offset;  ///< lowdim_dim each
  std::vector<float> action_scale, action_offset;  ///< action_dim each
  /// 1 for an action dimension that was constant in the training data (its
  /// value is then -offset, whatever the network samples); empty: none.
  /// Checkpoints from before this field: dimensions with scale exactly 1.
  std::vector<float> action_constant;
  /// From per-dimension minima and maxima.
  static void limits(const std::vector<float>& lo, const std::vector<float>& hi,
                     std::vector<float>& scale, std::vector<float>& offset);
};

/// A trained policy for inference. Not thread-safe; one per node.
class DiffusionPolicyModel {
 public:
  /// Loads a checkpoint written by `amflow train` (or save_checkpoint).
  /// @throws std::runtime_error naming `path` and what is wrong: missing
  /// file, not a policy checkpoint, an invalid config, a normaliser or a
  /// weight of the wrong size.
  static std::unique_ptr<DiffusionPolicyModel> load(const std::string& path);
  ~DiffusionPolicyModel();
  /// Intra-op threads of libtorch for this process (it is a process-wide
  /// setting). One is the right choice beside a simulator and controllers
  /// on a loaded machine: with two, OpenMP's spin-waiting threads lost their
  /// time slices to other processes (training ran 3x slower on the shared
  /// 2-core machine; a closed-loop inference took ~190 ms instead of ~50).
  static void set_num_threads(int n);

  /// Which implementation of the denoising network predict() runs.
  /// `native` (the default): amflow's own float32 kernels, weights packed
  /// at load and the step's and observation's conditioning hoisted out of
  /// the DDIM loop (src/native_unet.hpp); `torch`: libtorch's modules, the
  /// training code's forward, kept as the reference the native one is
  /// tested against (outputs equal within float rounding) and as the
  /// benchmark's baseline. The image encoder runs in libtorch either way.
  enum class Backend { native, torch };
  void set_backend(Backend b);
  Backend backend() const;

  const PolicyConfig& config() const;
  const Normalizer& normalizer() const;
  /// Writes this policy (config, normaliser, weights) as a checkpoint.
  void save(const std::string& path) const;
  std::size_t num_parameters() const;

  /// One inference: encodes the observation, then runs `ddim_steps` DDIM
  /// steps (the existing DdimSampler) from `noise`.
  /// @param images  obs_horizon pointers to image_height x image_width x 3 RGB8, oldest first
  /// @param lowdim  obs_horizon x lowdim_dim rows, raw (not normalised)
  /// @param noise   horizon x action_dim standard normal values (the caller's seeded draw)
  /// @param out     horizon x action_dim actions, raw (un-normalised)
  void predict(const std::uint8_t* const* images, const float* lowdim, const float* noise,
               int ddim_steps, float* out);

 private:
  DiffusionPolicyModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes an inference checkpoint with freshly initialised weights (seeded):
/// for tests and for checking a deployment before training.
void save_initial_checkpoint(const std::string& path, const PolicyConfig& cfg,
                             const Normalizer& norm, std::uint64_t seed);

}  // namespace amflow::policy
