# BC on OpenMicrowave — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO).
# Kitchen: batch 16, 300k gradient batches (official notes §3.5, §5.3); policy [128, 128] tanh (§5.1).
# Budget in gradient batches; eval.every counts batches.
format_version: 1
name: microwave-bc
task: microwave
demos: {dataset: difo/microwave/expert-v0, n_trajectories: 5}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 16
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [128, 128]
  activation: tanh
budget: {batches: 300000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
