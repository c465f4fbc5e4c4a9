# DIFO on the appendix Sine toy: 25,000 one-step expert pairs (s, s'), s' ≈ f(s).
# The paper gives no Sine hyper-parameters; these are its PointMaze settings with a budget
# that learns the curve in about two minutes on 2 CPU cores.
format_version: 1
name: sine-difo
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: difo
  bce_weight: 0.1
  mse_weight: 1.0
  logit_scale: 10
  emb_dim: 128
  units: [256, 256, 256]
  reward_t_range: [250, 750]
  n_reward_samples: 1
  disc_lr: 1.0e-4
  batch_size: 64
rl:
  algo: sac
  lr: 3.0e-4
  batch_size: 256
  gamma: 0.99
  net_arch: [256, 256, 256]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 20000}
eval: {every: 2000, episodes: 200}
log_every: 1000
seeds: [0, 1, 2]
device: auto
