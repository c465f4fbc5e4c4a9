# DIFO on AntMaze with the paper's settings: λ_BCE 0.01, emb_dim 128 (official notes §5.2 and the
# paper's table agree); SAC with the paper's round of 8 envs × 8 steps then 8 updates; policy
# [512]×3 (§5.1; SAC's ReLU); 3M env steps (official notes §4.1), 50 demos. Data
# efficiency (paper Fig. 4): 50 of the 200 collected demos.
format_version: 1
name: antmaze-difo-50
task: antmaze   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 50}
method:
  name: difo
  bce_weight: 0.01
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
  net_arch: [512, 512, 512]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 3000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
