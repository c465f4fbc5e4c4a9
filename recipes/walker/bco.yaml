# BCO(α) on Walker: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3: α 1.0, 3 envs, inverse model [1024]×2 as the authors' Walker config
# intends (their code never forwards it and uses 64)); 5M env steps (official notes §4.1).
# State-only: expert actions are never read. Policy activation relu (§5.1).
format_version: 1
name: walker-bco
task: walker   # paper Walker2d-v4; Walker2d-v5, the shipped demo's (tests/paper_hyperparameters.yaml)
demos: {dataset: difo/walker/expert-v0, n_trajectories: 1}
method:
  name: bco
  alpha: 1.0
  inverse_hidden: [1024, 1024]
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 3.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [512, 512, 512]
  activation: relu
  n_envs: 3
budget: {env_steps: 5000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
