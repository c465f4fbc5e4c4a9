# DIFO on Meta-World CloseDrawer (pixels).
# DIFO with the authors' small 2D U-Net (official notes §1.8): block channels (4, 8, 16), GroupNorm
# groups 4, 2 layers per block, the state encoded by NatureCNN to 16; λ_BCE 0.1 (§5.2). As the
# authors' code does (notes §1.5, §1.8): L^A and L^E drawn with independent (t, ε), and the
# condition s zoomed by one RandomResizedCrop per batch, at reward time too. With paired noise
# (difo's default) DIFO stayed at 10-18% over 74k-106k with either crop; with these two it is at
# 26% over that window and 44-50% at 106k, inside the paper's band (docs/benchmarks.md, issue 29).
# Backend (official notes §5.4, ppo_il_car; the authors' Meta-World config is the same): one PPO
# rollout of 8 envs × 1024 steps (8192 transitions) per round, 10 epochs of minibatch 128, lr 1e-4;
# the discriminator takes 64 steps per round from those 8192 transitions. SB3 CnnPolicy
# (NatureCNN, 512 features, no hidden layers after them: SB3's default for images), pixels uint8.
# 1M env steps (the sources give no budget for this task; our choice).
format_version: 1
name: drawer-difo
task: drawer
demos: {dataset: difo/drawer/expert.npz, n_trajectories: 1}
method:
  name: difo
  bce_weight: 0.1
  mse_weight: 1.0
  logit_scale: 10
  n_timesteps: 1000
  reward_t_range: [250, 750]
  n_reward_samples: 1
  paired_noise: false
  unet_channels: [4, 8, 16]
  unet_groups: 4
  unet_layers_per_block: 2
  condition_dim: 16
  condition_crop: 10   # the condition is 54 x 54: a region of 8-100% of the frame, resized to it
  condition_crop_mode: resized
  crop_at_reward: true
  disc_lr: 1.0e-3   # paper 1e-4: at 64 steps a round it leaves the U-Net untrained for ~7 rounds (issue 29)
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
  net_arch: []
  disc_buffer_size: 8192
budget: {env_steps: 1000000}
eval: {every: 81920, episodes: 20}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
