format_version: 1
name: pointmaze-umaze-bc
task: pointmaze-umaze
demos:
  dataset: difo/pointmaze-umaze/expert-v0
  n_trajectories: 60
method:
  name: bc
  lr: 0.0003
  batch_size: 128
  ent_weight: 0.001
  l2_weight: 0.0001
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
  env_steps: null
  batches: 100000
eval:
  every: 5000
  episodes: 20
  deterministic: true
checkpoint:
  every: 100000
  at_fractions:
  - 0.2
  - 0.4
  - 0.6
  - 0.8
log_every: 1000
seeds:
- 2
device: auto
action_noise: null
torch_threads: 1
