# The RL backend of recipes/antmaze.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: antmaze-true-reward
task: antmaze   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 100}
method: {name: true-reward}
rl:
  algo: sac
  lr: 3.0e-4
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  net_arch: [512, 512, 512]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 3000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
