format_version: 1
name: antmaze-depo
task: antmaze
demos:
  dataset: difo/antmaze/expert.npz
  n_trajectories: 100
  allow_other_task: false
method:
  disc_lr: 0.0001
  batch_size: 64
  n_disc_updates_per_round: 8
  max_grad_norm: null
  state_normalizer: expert-range
  name: depo
  hidden:
  - 128
  - 128
  - 128
  - 128
  - 128
  planner_weight: 0.1
  planner_batch_size: 256
  idm_lr: 0.0003
  idm_batch_size: 256
  n_idm_updates_per_round: 1
  idm_hidden: null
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
  env_steps: 300000
  batches: null
eval:
  every: 10000
  episodes: 20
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
