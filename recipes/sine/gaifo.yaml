# GAIfO on the Sine toy, with the same RL settings, budget and discriminator schedule as
# recipes/sine/difo.yaml so the two can be compared (the paper's Fig. 6 contrasts their rewards).
format_version: 1
name: sine-gaifo
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: gaifo
  hidden: [128, 128, 128, 128, 128]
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
