format_version: 1
name: drawer-bc
task: drawer
demos:
  dataset: difo/drawer/expert.npz
  n_trajectories: 1
  allow_other_task: false
method:
  name: bc
  lr: 0.0003
  batch_size: 128
  ent_weight: 0.001
  l2_weight: 0.0001
rl:
  algo: supervised
  net_arch: []
  activation: tanh
  n_envs: 8
  normalize_obs: true
budget:
  env_steps: null
  batches: 20000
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
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
