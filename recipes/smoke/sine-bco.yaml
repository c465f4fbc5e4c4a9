# Tiny BCO run on Sine for tests: a few iterations of collect, inverse model, BC.
format_version: 1
name: smoke-sine-bco
task: sine
demos: {dataset: difo/sine/expert.npz}
method: {name: bco, alpha: 0.005, inverse_hidden: [32, 32], inverse_steps: 20, bc_batches: 20}
rl: {algo: supervised, net_arch: [32, 32], n_envs: 4}
budget: {env_steps: 256}
eval: {every: 128, episodes: 8}
log_every: 64
seeds: [0]
device: cpu
