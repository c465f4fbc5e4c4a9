# Tiny DIFO run on antmaze for tests: real env and shipped demos, SAC shrunk to 256 env steps, then
# a two-episode evaluation.
format_version: 1
name: smoke-antmaze-difo
task: antmaze
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 4}
method: {name: difo, emb_dim: 16, units: [32, 32], batch_size: 32, n_disc_updates_per_round: 2}
rl: {algo: sac, batch_size: 64, net_arch: [32, 32], n_envs: 2, train_freq: 8, gradient_steps: 2,
     learning_starts: 32, buffer_size: 10000}
budget: {env_steps: 256}
eval: {every: 256, episodes: 2}
log_every: 128
seeds: [0]
device: cpu
torch_threads: 1                     # tiny nets: one thread avoids fused-Adam thread contention
