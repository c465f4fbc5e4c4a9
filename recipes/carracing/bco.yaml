# BCO on CarRacing (pixels).
# BCO (official notes §3.4, §5.3, CarRacing row): α 5, BC lr 1e-4, 2 envs; the inverse model is
# the conv trunk + [128, 128] on s, s' stacked as channels; the own-transition buffer is capped at
# 50,000 pixel pairs (1.6 GB as uint8) instead of 1M (33 GB).
# 3M env steps (official notes §4.1).
format_version: 1
name: carracing-bco
task: carracing   # paper CarRacing-v2, gone from gymnasium 1.x; its successor v3
demos: {dataset: difo/carracing/expert.npz, n_trajectories: 1}
method:
  name: bco
  alpha: 5.0
  inverse_hidden: [128, 128]   # the paper's commented-out row and the authors' config (their code built 64)
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  buffer_size: 50000
  lr: 1.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: []
  n_envs: 2
budget: {env_steps: 3000000}
eval: {every: 81920, episodes: 10}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
