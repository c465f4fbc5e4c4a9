# BCO(α) on FetchPush: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3; α 1.0, 1.5M env steps). State-only: expert actions are never read.
# tanh: the authors' FetchPush policy config sets no activation (SB3 ActorCriticPolicy's default).
format_version: 1
name: fetchpush-bco
task: fetchpush   # paper FetchPush-v2, gone from gymnasium-robotics 1.4; FetchPushDense-v4, same task
demos: {dataset: difo/fetchpush/expert-v0, n_trajectories: 50}
method:
  name: bco
  alpha: 1.0
  inverse_hidden: [128, 128]   # the paper's commented-out row and the authors' config (their code built 64)
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [256, 256, 256]
  activation: tanh
  n_envs: 8
budget: {env_steps: 1500000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
