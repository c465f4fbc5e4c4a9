# DIFO-NA on pointmaze: expert-only diffusion pre-training, frozen, reward −L_E with VecNormalize
# return scaling, then SAC with SB3's 1 gradient step per env step (official notes §3.6, §5.3).
format_version: 1
name: pointmaze-difo-na
task: pointmaze   # paper PointMaze_Medium-v3; its Dense variant (the reward is only logged)
demos: {dataset: difo/pointmaze/expert-v0, n_trajectories: 60}
method:
  name: difo-na
  pretrain_steps: 100000
  disc_lr: 1.0e-4   # the paper's; the authors' configured lr (their command ran Adam's 1e-3)
  batch_size: 64
  normalize_reward: true
  emb_dim: 128
  units: [512, 512, 512, 512]
  n_timesteps: 1000
  reward_t_range: [250, 750]
  n_reward_samples: 1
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
  train_freq: 1
  gradient_steps: 1
budget: {env_steps: 1000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
