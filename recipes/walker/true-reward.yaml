# The RL backend of recipes/walker.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: walker-true-reward
task: walker   # paper Walker2d-v4; Walker2d-v5, the shipped demo's (tests/paper_hyperparameters.yaml)
demos: {dataset: difo/walker/expert-v0, n_trajectories: 1}
method: {name: true-reward}
rl:
  algo: sac   # paper PPO; the authors' Walker ran SAC (sac_il): the table's RL row swaps Door and Walker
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
budget: {env_steps: 5000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
