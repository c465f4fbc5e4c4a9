# BC on pointmaze-umaze — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO).
# Budget in gradient batches; eval.every counts batches (official notes §3.5, §5.3).
format_version: 1
name: pointmaze-umaze-bc
task: pointmaze-umaze   # paper PointMaze (medium, 600 steps); this is its CPU-sized U-maze (300)
demos: {dataset: difo/pointmaze-umaze/expert-v0, n_trajectories: 60}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [256, 256, 256]
  activation: relu
budget: {batches: 100000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
