# Training config of the committed checkpoint checkpoints/handheld_indoor.pt.
# Paths are relative to this file. Reproduce (from the repository root):
#   amflow collect pipelines/collect_demos.yaml --demos 80 --seed 1000
#   amflow train plugins/policy_diffusion/configs/handheld_indoor.yaml
#   cp runs/train/handheld_indoor/policy.pt plugins/policy_diffusion/checkpoints/handheld_indoor.pt
dataset: ../../../data/demos_indoor.h5
output_dir: ../../../runs/train/handheld_indoor
seed: 0
max_demos: 80
steps: 6000
# The committed checkpoint ran all 6000 steps (47.5 min on one core of this
# 2-core machine while closed-loop evaluations used the other), on the
# demonstrations of pipelines/collect_demos.yaml (randomised lighting, the
# hand's wobble with corrective labels). stop_at: N stops on the
# way down this schedule; raising `steps` and resuming from train_state.pt
# trains further (on the stretched schedule).
batch_size: 64
lr: 5.0e-4
weight_decay: 1.0e-6
warmup_steps: 300
ema_power: 0.75
checkpoint_every: 250
log_every: 10
# UMI's colour augmentation (torchvision ColorJitter ranges): the outdoor
# field is lit by a low warm sun, the lab by four even lamps.
color_jitter: {brightness: 0.3, contrast: 0.4, saturation: 0.5, hue: 0.08}
threads: 1   # 2 threads ran 3x slower while other builds loaded the machine (OpenMP spin-waits)
resume: true
model:
  obs_horizon: 2
  horizon: 16
  action_steps: 8
  image_size: [96, 96]
  crop: 88
  encoder_channels: [16, 32, 64, 64]
  keypoints: 32   # robomimic-style keypoint maps with a learnt temperature
  image_feature_dim: 64
  down_dims: [64, 128, 256]
  kernel_size: 5
  n_groups: 8
  step_embed_dim: 64
  num_train_timesteps: 100
