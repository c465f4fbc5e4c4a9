# BCO(α) on AntMaze with action noise σ 0.5 (paper appendix): inverse dynamics on the agent's own
# data, BC on inferred expert actions (official notes §3.4, §5.3: α 0.2, 8 envs, inverse model
# [64]×2); 3M env steps (official notes §4.1), the paper's 100 demos. State-only: expert actions are
# never read. Policy activation tanh (§5.1).
format_version: 1
name: antmaze-noisy-bco
task: antmaze-noisy   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 100}
method:
  name: bco
  alpha: 0.2
  inverse_hidden: [128, 128]   # the paper's commented-out row and the authors' config (their code built 64)
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [512, 512, 512]
  activation: tanh
  n_envs: 8
budget: {env_steps: 3000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
