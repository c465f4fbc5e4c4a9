# DIFO-Uncond on the Sine toy with the same networks, schedule and budget as sine/difo.yaml.
format_version: 1
name: sine-difo-uncond
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: difo-uncond
  bce_weight: 1.0   # paper 0 with λ_MSE 1, against its own text ("only L_BCE"); the authors' 1 / 0
  mse_weight: 0.0   # paper 1: the table swaps the pair (see bce_weight)
  logit_scale: 1
  reward_logit_scale: 10   # the reward's λσ (the paper's λσ 10; logit_scale is its "Logit Scale" 1)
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
