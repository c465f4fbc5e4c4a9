# DIFO-Uncond (joint diffusion over (s, s'), BCE only, logit scale 1, reward λσ 10) on OpenMicrowave.
# Kitchen backend (official notes §5.4, ppo_il_car): one PPO rollout of 8 envs × 1024 steps
# (8192 transitions) per round, 10 epochs of minibatch 128, lr 1e-4; the discriminator takes
# 64 steps per round from the last 8192 agent transitions. 5M env steps (official notes §4.1;
# the paper's appendix table has no OpenMicrowave column). Policy [128, 128], tanh (§5.1).
format_version: 1
name: microwave-difo-uncond
task: microwave
demos: {dataset: difo/microwave/expert-v0, n_trajectories: 5}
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
  n_disc_updates_per_round: 64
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
