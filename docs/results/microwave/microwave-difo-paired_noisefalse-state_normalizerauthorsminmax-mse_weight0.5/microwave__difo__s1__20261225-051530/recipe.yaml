format_version: 1
name: microwave-difo-paired_noisefalse-state_normalizerauthorsminmax-mse_weight0.5
task: microwave
demos:
  dataset: difo/microwave/expert-v0
  n_trajectories: 5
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
  n_disc_updates_per_round: 64
  max_grad_norm: null
  state_normalizer: authors-minmax
  name: difo
  bce_weight: 0.1
  mse_weight: 0.5
  logit_scale: 10.0
  reward_logit_scale: null
  emb_dim: 256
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
  algo: ppo
  lr: 0.0001
  n_envs: 8
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.6
  net_arch:
  - 128
  - 128
  log_std_init: 0.0
  disc_buffer_size: 8192
  normalize_obs: true
budget:
  env_steps: 1000000
  batches: null
eval:
  every: 81920
  episodes: 20
  deterministic: true
checkpoint:
  every: 49152
  at_fractions: []
log_every: 8192
seeds:
- 1
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
