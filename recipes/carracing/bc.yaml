# BC on CarRacing (pixels).
# BC (PRIVILEGED: the expert's actions) with the CnnPolicy; batch 128, lr 3e-4, l2 1e-4 and
# 500k batches (official notes §5.3; the authors' CarRacing override has a typo, so these defaults ran).
format_version: 1
name: carracing-bc
task: carracing   # paper CarRacing-v2, gone from gymnasium 1.x; its successor v3
demos: {dataset: difo/carracing/expert.npz, n_trajectories: 1}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: []
budget: {batches: 500000}
eval: {every: 10000, episodes: 10}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
