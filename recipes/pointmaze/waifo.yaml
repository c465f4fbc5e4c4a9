# WAIfO on PointMaze Medium with the paper's settings (appendix Table 7, official notes §3.3, §5.3).
format_version: 1
name: pointmaze-waifo
task: pointmaze   # paper PointMaze_Medium-v3; its Dense variant (the reward is only logged)
demos: {dataset: difo/pointmaze/expert-v0, n_trajectories: 60}
method:
  name: waifo
  hidden: [128, 128, 128, 128, 128]
  epsilon: 1.0e-3
  max_grad_norm: 1.0
  disc_lr: 1.0e-4
  batch_size: 64
  n_disc_updates_per_round: 8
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
budget: {env_steps: 1000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
