# BCO(α) on AdroitDoor: inverse dynamics on the agent's own data, BC on inferred expert actions
# (official notes §3.4, §5.3; Door α 5, policy lr 1e-4). State-only: expert actions are never read.
# Policy [64, 64] tanh as the Door PPO policy (§5.1); 10M env steps (§4.1).
format_version: 1
name: door-bco
task: door   # paper AdroitHandDoorCustom-v1 = AdroitHandDoor-v1 with success at 0.5 rad, as here
demos: {dataset: difo/door/expert-v0, n_trajectories: 50}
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
  net_arch: [64, 64]
  activation: tanh
  n_envs: 8
budget: {env_steps: 10000000}
eval: {every: 20480, episodes: 20}
log_every: 2048
seeds: [0, 1, 2, 3, 4]
device: auto
