# Tiny DIFO run on AdroitDoor for tests: real env and demos, the Door's PPO backend shrunk to one
# round of 2 envs × 64 steps, then a two-episode evaluation.
format_version: 1
name: smoke-door-difo
task: door
demos: {dataset: difo/door/expert-v0, n_trajectories: 2}
method: {name: difo, emb_dim: 16, units: [32, 32], batch_size: 32, n_disc_updates_per_round: 2}
rl: {algo: ppo, n_envs: 2, n_steps: 64, batch_size: 64, n_epochs: 2, net_arch: [32, 32],
     disc_buffer_size: 1024}
budget: {env_steps: 128}
eval: {every: 128, episodes: 2}
log_every: 128
seeds: [0]
device: cpu
torch_threads: 1                     # tiny nets: one thread avoids fused-Adam thread contention
