# DIFO-Uncond (joint diffusion over (s, s'), BCE only, logit scale 1, reward λσ 10) on AntMaze; emb_dim 128
# as DIFO's; policy [512]×3 (§5.1; SAC's ReLU); 3M env steps (official notes §4.1), the paper's 100
# demos.
format_version: 1
name: antmaze-difo-uncond
task: antmaze   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 100}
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
  net_arch: [512, 512, 512]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 3000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
