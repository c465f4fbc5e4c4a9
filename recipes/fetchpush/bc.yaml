# BC on FetchPush — PRIVILEGED: reads the expert's actions (an upper-bound baseline, not LfO).
# Budget in gradient batches (500k, appendix Table 7); eval.every counts batches (official notes
# §3.5, §5.3). tanh: the authors' FetchPush policy config sets no activation (SB3's default).
format_version: 1
name: fetchpush-bc
task: fetchpush   # paper FetchPush-v2, gone from gymnasium-robotics 1.4; FetchPushDense-v4, same task
demos: {dataset: difo/fetchpush/expert-v0, n_trajectories: 50}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4
rl:
  algo: supervised
  net_arch: [256, 256, 256]
  activation: tanh
budget: {batches: 500000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
