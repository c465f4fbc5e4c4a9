# DIFO-Uncond (joint diffusion over (s, s'), BCE only, logit scale 1, reward λσ 10) on pointmaze-umaze, the paper's settings.
format_version: 1
name: pointmaze-umaze-difo-uncond
task: pointmaze-umaze   # paper PointMaze (medium, 600 steps); this is its CPU-sized U-maze (300)
demos: {dataset: difo/pointmaze-umaze/expert-v0, n_trajectories: 60}
method:
  name: difo-uncond
  bce_weight: 1.0   # paper 0 with λ_MSE 1, against its own text ("only L_BCE"); the authors' 1 / 0
  mse_weight: 0.0   # paper 1: the table swaps the pair (see bce_weight)
  logit_scale: 1
  reward_logit_scale: 10   # the reward's λσ (the paper's λσ 10; logit_scale is its "Logit Scale" 1)
  emb_dim: 128
  units: [256, 256, 256]
  n_timesteps: 1000
  reward_t_range: [250, 750]
  n_reward_samples: 1
  paired_noise: false   # the authors': (t, ε) drawn per label (issue 43)
  state_normalizer: authors-minmax   # the authors' MinMaxNorm (issue 43)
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
budget: {env_steps: 300000}   # paper 1M on PointMaze; this CPU-sized variant trains 300k
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
