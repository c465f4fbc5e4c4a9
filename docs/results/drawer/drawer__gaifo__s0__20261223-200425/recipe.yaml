format_version: 1
name: drawer-gaifo-env_steps200000
task: drawer
demos:
  dataset: difo/drawer/expert.npz
  n_trajectories: 1
  allow_other_task: false
method:
  disc_lr: 0.0001
  batch_size: 16
  n_disc_updates_per_round: 64
  max_grad_norm: null
  state_normalizer: expert-range
  name: gaifo
  hidden:
  - 256
  - 256
  - 256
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
  net_arch: []
  disc_buffer_size: 8192
  normalize_obs: true
budget:
  env_steps: 200000
  batches: null
eval:
  every: 81920
  episodes: 20
  deterministic: true
checkpoint:
  every: 100000
  at_fractions:
  - 0.2
  - 0.4
  - 0.6
  - 0.8
log_every: 8192
seeds:
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
