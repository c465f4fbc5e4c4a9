format_version: 1
name: walker-difo-uncond
task: walker
demos:
  dataset: difo/walker/expert-v0
  n_trajectories: 1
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
  disc_lr: 0.0001
  batch_size: 64
  n_disc_updates_per_round: 8
  max_grad_norm: null
  state_normalizer: authors-minmax
  name: difo-uncond
  bce_weight: 1.0
  mse_weight: 0.0
  logit_scale: 1.0
  reward_logit_scale: 10.0
  emb_dim: 128
  units:
  - 256
  - 256
  - 256
  n_timesteps: 1000
  reward_t_range:
  - 250
  - 750
  n_reward_samples: 1
  paired_noise: false
  mse_on_agent: false
  mse_average: expert
rl:
  algo: sac
  lr: 0.0003
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  ent_coef: auto
  net_arch:
  - 512
  - 512
  - 512
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
  normalize_obs: true
budget:
  env_steps: 1000000
  batches: null
eval:
  every: 10000
  episodes: 20
  deterministic: true
checkpoint:
  every: 49152
  at_fractions: []
log_every: 2000
seeds:
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
