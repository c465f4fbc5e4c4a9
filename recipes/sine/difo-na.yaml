# DIFO-NA on sine: expert-only diffusion pre-training, frozen, reward −L_E with VecNormalize
# return scaling, then SAC with SB3's 1 gradient step per env step (official notes §3.6, §5.3).
# Sine: reward timesteps [0, 250) and 20k pre-training steps, as sine/difo.yaml explains.
format_version: 1
name: sine-difo-na
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: difo-na
  pretrain_steps: 20000
  disc_lr: 1.0e-3
  batch_size: 64
  normalize_reward: true
  emb_dim: 128
  units: [512, 512, 512, 512]
  n_timesteps: 1000
  reward_t_range: [0, 250]
  n_reward_samples: 1
rl:
  algo: sac
  lr: 1.0e-3   # paper 3e-4 (its RL table, for the benchmark tasks); this toy learns in 64k steps with 1e-3
  batch_size: 256
  gamma: 0.99
  net_arch: [64, 64]
  n_envs: 8
  train_freq: 1
  gradient_steps: 1
budget: {env_steps: 64000}
eval: {every: 4000, episodes: 400}
log_every: 2000
seeds: [0, 1, 2]
device: auto
