# BC on AdroitDoor — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO).
# Door: batch 128, lr 1e-4, l2 1e-4, 500k gradient batches (official notes §3.5, §5.3); policy
# [64, 64] tanh (§5.1). Budget in gradient batches; eval.every counts batches.
format_version: 1
name: door-bc
task: door   # paper AdroitHandDoorCustom-v1 = AdroitHandDoor-v1 with success at 0.5 rad, as here
demos: {dataset: difo/door/expert-v0, n_trajectories: 50}
method:
  name: bc
  lr: 1.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [64, 64]
  activation: tanh
budget: {batches: 500000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
