# BCO(α) on sine: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3; α 0.01). State-only: expert actions are never read.
format_version: 1
name: sine-bco
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: bco
  alpha: 0.01
  inverse_hidden: [64, 64]
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [64, 64]
  activation: relu
  n_envs: 8
budget: {env_steps: 64000}
eval: {every: 4000, episodes: 400}
log_every: 2000
seeds: [0, 1, 2]
device: auto
