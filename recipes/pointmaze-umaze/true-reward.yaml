# The RL backend of recipes/pointmaze-umaze.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: pointmaze-umaze-true-reward
task: pointmaze-umaze   # paper PointMaze (medium, 600 steps); this is its CPU-sized U-maze (300)
demos: {dataset: difo/pointmaze-umaze/expert-v0, n_trajectories: 60}
method: {name: true-reward}
rl:
  algo: sac
  lr: 3.0e-4
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  net_arch: [256, 256, 256]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 300000}   # paper 1M on PointMaze; this CPU-sized variant trains 300k
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
