format_version: 1
name: pointmaze-umaze-iq-learn
task: pointmaze-umaze
demos:
  dataset: difo/pointmaze-umaze/expert-v0
  n_trajectories: 60
  allow_other_task: false
method:
  name: iq-learn
  batch_size: 256
  actor_lr: 3.0e-05
  critic_lr: 0.0003
  ent_coef: 0.01
  chi2_alpha: null
  expert_q: agent_actions
rl:
  algo: sac
  lr: 0.0003
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  ent_coef: 0.01
  net_arch:
  - 256
  - 256
  - 256
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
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
- 0
device: auto
precision: auto
compile: false
action_noise: null
torch_threads: 1
