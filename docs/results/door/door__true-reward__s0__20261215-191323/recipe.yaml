format_version: 1
name: door-true-reward
task: door
demos:
  dataset: difo/door/expert-v0
  n_trajectories: 50
  allow_other_task: false
method:
  name: true-reward
rl:
  algo: ppo
  lr: 0.0001
  n_envs: 8
  n_steps: 256
  batch_size: 128
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.6
  net_arch:
  - 64
  - 64
  disc_buffer_size: 10000
  normalize_obs: true
budget:
  env_steps: 2000000
  batches: null
eval:
  every: 20480
  episodes: 20
  deterministic: true
checkpoint:
  every: 100000
  at_fractions:
  - 0.2
  - 0.4
  - 0.6
  - 0.8
log_every: 2048
seeds:
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
