# BC on AntMaze with action noise σ 0.5 (paper appendix) — PRIVILEGED: reads the expert's actions
# (an upper-bound baseline, not LfO). Budget in gradient batches (500k, appendix Table 7); l2 1.0e-4
# (the paper's; the authors' 1e-3, official notes §3.5); eval.every counts batches. Policy activation tanh (§5.1).
format_version: 1
name: antmaze-noisy-bc
task: antmaze-noisy   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 100}
method:
  name: bc
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-3
  l2_weight: 1.0e-4   # the paper's (the authors' AntMaze override was 1e-3)
rl:
  algo: supervised
  net_arch: [512, 512, 512]
  activation: tanh
budget: {batches: 500000}
eval: {every: 5000, episodes: 20}
log_every: 1000
seeds: [0, 1, 2, 3, 4]
device: auto
