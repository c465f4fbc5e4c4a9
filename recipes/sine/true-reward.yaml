# The RL backend of recipes/sine.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: sine-true-reward
task: sine
demos: {dataset: difo/sine/expert.npz}
method: {name: true-reward}
rl:
  algo: sac
  lr: 1.0e-3   # paper 3e-4 (its RL table, for the benchmark tasks); this toy learns in 64k steps with 1e-3
  batch_size: 256
  gamma: 0.99
  net_arch: [64, 64]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 64000}
eval: {every: 4000, episodes: 400}
log_every: 2000
seeds: [0, 1, 2]
device: auto
