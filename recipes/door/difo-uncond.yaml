# DIFO-Uncond (joint diffusion over (s, s'), BCE only, logit scale 1, reward λσ 10) on AdroitDoor.
# Door backend (official notes §5.4, ppo_il_door): one PPO rollout of 8 envs × 256 steps (2048
# transitions) per round, 5 epochs of minibatch 128, lr 1e-4; the discriminator takes 8 steps per
# round from the last 10,000 agent transitions. 10M env steps (official notes §4.1). Policy
# [64, 64], tanh (§5.1).
format_version: 1
name: door-difo-uncond
task: door   # paper AdroitHandDoorCustom-v1 = AdroitHandDoor-v1 with success at 0.5 rad, as here
demos: {dataset: difo/door/expert-v0, n_trajectories: 50}
method:
  name: difo-uncond
  bce_weight: 1.0   # paper 0 with λ_MSE 1, against its own text ("only L_BCE"); the authors' 1 / 0
  mse_weight: 0.0   # paper 1: the table swaps the pair (see bce_weight)
  logit_scale: 1
  reward_logit_scale: 10   # the reward's λσ (the paper's λσ 10; logit_scale is its "Logit Scale" 1)
  emb_dim: 128
  units: [256, 256, 256]
  n_timesteps: 1000
  reward_t_range: [250, 750]
  n_reward_samples: 1
  paired_noise: false   # the authors': (t, ε) drawn per label (issue 43)
  state_normalizer: authors-minmax   # the authors' MinMaxNorm (issue 43)
  disc_lr: 1.0e-4
  batch_size: 64
  n_disc_updates_per_round: 8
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
