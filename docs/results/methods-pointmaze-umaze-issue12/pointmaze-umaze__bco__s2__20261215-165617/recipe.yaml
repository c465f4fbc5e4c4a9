format_version: 1
name: pointmaze-umaze-bco
task: pointmaze-umaze
demos:
  dataset: difo/pointmaze-umaze/expert-v0
  n_trajectories: 60
method:
  name: bco
  alpha: 0.01
  inverse_hidden:
  - 128
  - 128
  inverse_lr: 0.0001
  inverse_batch_size: 32
  inverse_steps: null
  buffer_size: 1000000
  lr: 0.0003
  batch_size: 128
  bc_batches: null
  ent_weight: 0.0001
  l2_weight: 0.001
rl:
  algo: supervised
  net_arch:
  - 256
  - 256
  - 256
  activation: relu
  n_envs: 8
  normalize_obs: true
budget:
  env_steps: 60000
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
- 2
device: auto
action_noise: null
torch_threads: 1
