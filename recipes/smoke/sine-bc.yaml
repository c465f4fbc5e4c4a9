# Tiny BC run on Sine for tests (BC reads the expert's actions; its budget is in batches).
format_version: 1
name: smoke-sine-bc
task: sine
demos: {dataset: difo/sine/expert.npz}
method: {name: bc, batch_size: 32}
rl: {algo: supervised, net_arch: [32, 32]}
budget: {batches: 64}
eval: {every: 32, episodes: 8}
log_every: 16
seeds: [0]
device: cpu
