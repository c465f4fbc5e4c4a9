# Tiny DIFO-NA run on Sine for tests: a short pre-training, then a few RL rounds.
format_version: 1
name: smoke-sine-difo-na
task: sine
demos: {dataset: difo/sine/expert.npz}
method: {name: difo-na, emb_dim: 16, units: [32, 32], batch_size: 32, pretrain_steps: 50}
rl: {algo: sac, batch_size: 64, net_arch: [32, 32], n_envs: 4, train_freq: 4, gradient_steps: 2,
     learning_starts: 32}
budget: {env_steps: 256}
eval: {every: 128, episodes: 8}
log_every: 64
seeds: [0]
device: cpu
