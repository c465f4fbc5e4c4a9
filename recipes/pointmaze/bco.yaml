# BCO(α) on pointmaze: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3; α 0.01). State-only: expert actions are never read.
format_version: 1
name: pointmaze-bco
task: pointmaze   # paper PointMaze_Medium-v3; its Dense variant (the reward is only logged)
demos: {dataset: difo/pointmaze/expert-v0, n_trajectories: 60}
method:
  name: bco
  alpha: 0.01
  inverse_hidden: [128, 128]   # the paper's commented-out row and the authors' config (their code built 64)
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [256, 256, 256]
  activation: relu
  n_envs: 8
budget: {env_steps: 1000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
