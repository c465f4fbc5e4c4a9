format_version: 1
name: microwave-bc-deterministicfalse
task: microwave
demos:
  dataset: difo/microwave/expert-v0
  n_trajectories: 5
  allow_other_task: false
method:
  name: bc
  lr: 0.0003
  batch_size: 16
  ent_weight: 0.001
  l2_weight: 0.0001
rl:
  algo: supervised
  net_arch:
  - 128
  - 128
  activation: tanh
  n_envs: 8
  normalize_obs: true
budget:
  env_steps: null
  batches: 300000
eval:
  every: 5000
  episodes: 20
  deterministic: false
checkpoint:
  every: 49152
  at_fractions: []
log_every: 1000
seeds:
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
