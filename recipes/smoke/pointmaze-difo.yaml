# Tiny DIFO run on PointMaze for tests: real env and demos, two short evaluations.
format_version: 1
name: smoke-pointmaze-difo
task: pointmaze
demos: {dataset: difo/pointmaze/expert-v0, n_trajectories: 2}
method: {name: difo, emb_dim: 16, units: [32, 32], batch_size: 32, n_disc_updates_per_round: 2}
rl: {algo: sac, batch_size: 64, net_arch: [32, 32], n_envs: 2, train_freq: 8, gradient_steps: 2,
     learning_starts: 32, buffer_size: 10000}
budget: {env_steps: 1280}
eval: {every: 640, episodes: 2}
log_every: 320
seeds: [0]
device: cpu
