# BC on sine — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO).
# Budget in gradient batches; eval.every counts batches (official notes §3.5, §5.3).
format_version: 1
name: sine-bc
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [64, 64]
  activation: relu
budget: {batches: 20000}
eval: {every: 2000, episodes: 400}
log_every: 1000
seeds: [0, 1, 2]
device: auto
