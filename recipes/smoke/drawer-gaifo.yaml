# Tiny GAIFO run on drawer for tests: real pixel env and shipped demos, one PPO round of
# 2 envs × 32 steps, then a one-episode evaluation.
format_version: 1
name: smoke-drawer-gaifo
task: drawer
demos: {dataset: difo/drawer/expert.npz, n_trajectories: 1}
method: {name: gaifo, hidden: [32], batch_size: 16, n_disc_updates_per_round: 2}
rl: {algo: ppo, n_envs: 2, n_steps: 32, batch_size: 32, n_epochs: 1, net_arch: [], disc_buffer_size: 64}
budget: {env_steps: 64}
eval: {every: 64, episodes: 1}
log_every: 64
seeds: [0]
device: cpu
torch_threads: 1
