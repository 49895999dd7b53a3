#pragma once
/// @file
/// DDPM training of the Diffusion Policy (without libtorch in the header):
/// epsilon prediction on the squaredcos_cap_v2 schedule of NoiseSchedule,
/// AdamW with linear warm-up then cosine decay, an EMA of the weights
/// (Diffusion Policy's schedule: decay = 1 - (1 + step)^-power, capped), a
/// resumable training state, and the EMA weights + normaliser + config saved
/// together as the inference checkpoint.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "amflow/policy/augment.hpp"
#include "amflow/policy/dataset.hpp"
#include "amflow/policy/policy_model.hpp"

namespace amflow::policy {

struct TrainConfig {
  std::string dataset;     ///< HDF5 file (dataset.hpp)
  /// The camera's dataset under obs/ in a file from another tool (ReadOptions).
  std::string dataset_image_key;
  std::string output_dir;  ///< policy.pt (inference) and train_state.pt (resume) go here
  PolicyConfig model;
  int max_demos = 0;  ///< use the first N demos (0: all)
  /// Colour augmentation of the training crops (one draw per sample, the
  /// same for all its observation frames); all 0: none.
  ColorJitter color_jitter;
  int steps = 4000;
  int batch_size = 64;
  double lr = 3e-4;
  double weight_decay = 1e-6;
  int warmup_steps = 200;
  double ema_power = 0.75;
  double ema_max_decay = 0.9999;
  int checkpoint_every = 500;  ///< steps between saved states
  int log_every = 10;
  int threads = 1;  ///< intra-op threads of libtorch
  std::uint64_t seed = 0;
  bool resume = true;  ///< continue from output_dir/train_state.pt if present
  /// Stop (and save) once this step is reached, to train in slices; 0: run to `steps`.
  int stop_at = 0;
  std::string source;  ///< the file the config came from (for messages)
};

/// Reads a training config (YAML; relative paths resolved against its
/// folder). @throws std::runtime_error naming the file, the key and what is
/// expected; unknown keys are errors.
TrainConfig load_train_config(const std::string& path);

struct TrainProgress {
  int step = 0, total = 0;
  double loss = 0.0;  ///< mean loss since the previous report
  double lr = 0.0;
  double elapsed_s = 0.0;  ///< wall time of this process's training so far
  double samples_per_s = 0.0;
  bool resumed = false;
};

struct TrainSummary {
  int steps_done = 0, start_step = 0;
  double first_loss = 0.0, last_loss = 0.0;  ///< mean over the first and last log windows
  double seconds = 0.0;
  std::size_t samples = 0, parameters = 0;
  bool interrupted = false;  ///< should_stop() ended it early (its state saved)
};

/// Trains on `demos` (or cfg.dataset if `demos` is empty). Writes
/// output_dir/policy.pt and train_state.pt (each replaced atomically: a
/// process killed at any moment leaves the previous ones whole) at every
/// checkpoint and at the end. `should_stop`, polled before every step,
/// ends training early with its state saved, so that a resumed run goes
/// on from that step (SIGINT, SIGTERM).
TrainSummary train(const TrainConfig& cfg, const std::vector<Demo>& demos,
                   const std::function<void(const TrainProgress&)>& on_progress = {},
                   const std::function<bool()>& should_stop = {});

}  // namespace amflow::policy
