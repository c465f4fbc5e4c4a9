# DIFO on PointMaze Medium with the paper's settings (appendix Table 7, official notes §5.2).
format_version: 1
name: pointmaze-difo
task: pointmaze   # paper PointMaze_Medium-v3; its Dense variant (the reward is only logged)
demos: {dataset: difo/pointmaze/expert-v0, n_trajectories: 60}
method:
  name: difo
  bce_weight: 0.1
  mse_weight: 1.0
  logit_scale: 10
  emb_dim: 128
  units: [256, 256, 256]
  n_timesteps: 1000
  reward_t_range: [250, 750]
  n_reward_samples: 1
  paired_noise: false   # the authors': (t, ε) drawn per label (issue 43)
  state_normalizer: authors-minmax   # the authors' MinMaxNorm (issue 43)
  mse_average: batch   # the authors' mean over the whole batch (issue 43)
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
