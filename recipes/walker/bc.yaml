# BC on Walker — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO). Budget
# in gradient batches (500k, appendix Table 7); l2 1.0e-4 (official notes §3.5, §5.3); eval.every
# counts batches. Policy activation relu (§5.1).
format_version: 1
name: walker-bc
task: walker   # paper Walker2d-v4; Walker2d-v5, the shipped demo's (tests/paper_hyperparameters.yaml)
demos: {dataset: difo/walker/expert-v0, n_trajectories: 1}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [512, 512, 512]
  activation: relu
budget: {batches: 500000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
