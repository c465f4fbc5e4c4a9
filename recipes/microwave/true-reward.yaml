# The RL backend of recipes/microwave.yaml on the env's true reward: PRIVILEGED, not imitation.
# The reference for what RL itself reaches at each budget (issue 15): the same RL settings,
# envs, budget and evaluation as the DIFO recipe; the demos are loaded but never read.
format_version: 1
name: microwave-true-reward
task: microwave
demos: {dataset: difo/microwave/expert-v0, n_trajectories: 5}
method: {name: true-reward}
rl:
  algo: ppo
  lr: 1.0e-4
  n_envs: 8
  n_steps: 1024
  batch_size: 128
  n_epochs: 10   # paper 5 (its PPO table is the Door config); the authors' ppo_il_car ran 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2   # paper 0.001, evidently a typo (it would barely move the policy); the authors' 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.6
  net_arch: [128, 128]
  disc_buffer_size: 8192
budget: {env_steps: 5000000}
eval: {every: 81920, episodes: 20}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
