# DIFO on FetchPush with the paper's settings: λ_BCE 0.01, emb_dim 128 (the appendix table; the
# authors' exp_config had 0.1 and 256, official notes §5.2) and the paper's 1.5M env steps.
format_version: 1
name: fetchpush-difo
task: fetchpush   # paper FetchPush-v2, gone from gymnasium-robotics 1.4; FetchPushDense-v4, same task
demos: {dataset: difo/fetchpush/expert-v0, n_trajectories: 50}
method:
  name: difo
  bce_weight: 0.01   # the paper's (the authors' exp_config had 0.1)
  mse_weight: 1.0
  logit_scale: 10
  emb_dim: 128   # the paper's (the authors' exp_config had 256)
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
budget: {env_steps: 1500000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
