# DIFO on the appendix Sine toy: 25,000 one-step expert pairs (s, s'), s' = f(s) + N(0, 0.05²).
# The paper gives no Sine hyper-parameters. Chosen by measurement here (seed 0, 48k env steps,
# one core) so that the quickstart learns visibly in about two minutes:
# - small networks and learning rates of 1e-3, 32 discriminator steps per round: the paper's
#   PointMaze settings (256-wide nets, lr 1e-4, 8 steps) had not moved off the do-nothing policy
#   (return -0.16) after 20k steps;
# - reward timesteps t in [0, 250): the expert's noise (0.05) is finer than single-step losses
#   at t in [250, 750) resolve: the reward's argmax over s' missed f(s) by 0.20 there and by 0.05
#   here, and the final return was -0.100 with the paper's range and -0.057 with this one.
# With 64k steps seeds 1 and 2 reach -0.040 and -0.034, the expert demos' own -0.038.
format_version: 1
name: sine-difo
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: difo
  bce_weight: 0.1
  mse_weight: 1.0
  logit_scale: 10
  emb_dim: 32
  units: [64, 64]
  reward_t_range: [0, 250]
  n_reward_samples: 1
  disc_lr: 1.0e-3
  batch_size: 64
  n_disc_updates_per_round: 32
rl:
  algo: sac
  lr: 1.0e-3   # paper 3e-4 (its RL table, for the benchmark tasks); this toy learns in 64k steps with 1e-3
  batch_size: 256
  gamma: 0.99
  net_arch: [64, 64]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 64000}
eval: {every: 4000, episodes: 400}
log_every: 2000
seeds: [0, 1, 2]
device: auto
