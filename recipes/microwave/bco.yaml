# BCO(α) on OpenMicrowave: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3; Kitchen α 5, policy lr 1e-4). State-only: expert actions are never read.
# Policy [128, 128] tanh as the Kitchen PPO policy (§5.1); 5M env steps (§4.1).
format_version: 1
name: microwave-bco
task: microwave
demos: {dataset: difo/microwave/expert-v0, n_trajectories: 5}
method:
  name: bco
  alpha: 5.0
  inverse_hidden: [128, 128]   # the paper's commented-out row and the authors' config (their code built 64)
  inverse_lr: 1.0e-4
  inverse_batch_size: 32
  lr: 1.0e-4
  batch_size: 128
  ent_weight: 1.0e-4
  l2_weight: 1.0e-3
rl:
  algo: supervised
  net_arch: [128, 128]
  activation: tanh
  n_envs: 8
budget: {env_steps: 5000000}
eval: {every: 81920, episodes: 20}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
