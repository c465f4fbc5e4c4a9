format_version: 1
name: sine-difo
task: sine
demos:
  dataset: difo/sine/expert.npz
  n_trajectories: null
  allow_other_task: false
method:
  unet_channels:
  - 4
  - 8
  - 16
  unet_groups: 4
  unet_layers_per_block: 2
  condition_dim: 16
  condition_crop: 0
  condition_crop_mode: translate
  crop_at_reward: false
  unet_time_scale_shift: default
  disc_lr: 0.001
  batch_size: 64
  n_disc_updates_per_round: 32
  max_grad_norm: null
  state_normalizer: expert-range
  name: difo
  bce_weight: 0.1
  mse_weight: 1.0
  logit_scale: 10.0
  reward_logit_scale: null
  emb_dim: 32
  units:
  - 64
  - 64
  n_timesteps: 1000
  reward_t_range:
  - 0
  - 250
  n_reward_samples: 1
  paired_noise: true
  mse_on_agent: false
  mse_average: expert
rl:
  algo: sac
  lr: 0.001
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  ent_coef: auto
  net_arch:
  - 64
  - 64
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
  normalize_obs: true
budget:
  env_steps: 64000
  batches: null
eval:
  every: 4000
  episodes: 400
  deterministic: true
checkpoint:
  every: 100000
  at_fractions:
  - 0.2
  - 0.4
  - 0.6
  - 0.8
log_every: 2000
seeds:
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
