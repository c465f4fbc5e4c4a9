# The RL backend of recipes/door.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: door-true-reward
task: door   # paper AdroitHandDoorCustom-v1 = AdroitHandDoor-v1 with success at 0.5 rad, as here
demos: {dataset: difo/door/expert-v0, n_trajectories: 50}
method: {name: true-reward}
rl:
  algo: ppo   # paper SAC; the authors' Door ran PPO (ppo_il_door): the table's RL row swaps Door and Walker
  lr: 1.0e-4
  n_envs: 8
  n_steps: 256
  batch_size: 128
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2   # paper 0.001, evidently a typo (it would barely move the policy); the authors' 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.6
  net_arch: [64, 64]
  disc_buffer_size: 10000   # paper 1M (the SAC replay size); the authors' PPO Door used the last 10,000
budget: {env_steps: 10000000}
eval: {every: 20480, episodes: 20}
log_every: 2048
seeds: [0, 1, 2, 3, 4]
device: auto
