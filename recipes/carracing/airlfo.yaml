# AIRLfO on CarRacing (pixels).
# AIRLfO with CNN nets (official notes §3.2, §5.3): g(s) the CNN + MLP [256]×3, potential h(s) the
# CNN + MLP [128, 128]; lr 1e-5 (the paper's table; the authors' car config had 1e-4), demo batch 16.
# Backend (official notes §5.4, ppo_il_car; the authors' Meta-World config is the same): one PPO
# rollout of 8 envs × 1024 steps (8192 transitions) per round, 10 epochs of minibatch 128, lr 1e-4;
# the discriminator takes 64 steps per round from those 8192 transitions. SB3 CnnPolicy
# (NatureCNN, 512 features, no hidden layers after them: SB3's default for images), pixels uint8.
# 3M env steps (official notes §4.1).
format_version: 1
name: carracing-airlfo
task: carracing   # paper CarRacing-v2, gone from gymnasium 1.x; its successor v3
demos: {dataset: difo/carracing/expert.npz, n_trajectories: 1}
method:
  name: airlfo
  hidden: [256, 256, 256]   # paper 128×5 (the state tasks' MLP); the authors' CnnRewardNet MLP after the conv trunk
  potential_hidden: [128, 128]
  gamma: 0.99
  disc_lr: 1.0e-5   # the paper's (the authors' car config kept 1e-4)
  batch_size: 16   # paper 64 (the state tasks' default); the authors' 16 for the CNN discriminator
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
  disc_buffer_size: 8192   # paper 1M (the SAC replay size); the authors' ppo_il_car used one 8192 rollout
budget: {env_steps: 3000000}
eval: {every: 81920, episodes: 10}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
