# IQ-Learn (state-only) on the Sine toy, with the RL settings, budget and evaluation of
# recipes/sine/gaifo.yaml. The paper has no Sine column for IQ-Learn. Expect no learning: every
# Sine step ends its episode and expert and agent states share U[0, 1], so the state-only
# objective sees nothing of s' (src/difo_cli/methods/iq_learn.py, docstring (3)).
# The SAC agent is built with method.critic_lr, method.ent_coef and method.batch_size in place of
# rl.lr, rl.ent_coef and rl.batch_size (kept equal below); the actor runs at method.actor_lr.
format_version: 1
name: sine-iq-learn
task: sine
demos: {dataset: difo/sine/expert.npz}
method:
  name: iq-learn
  batch_size: 256
  actor_lr: 1.0e-4   # the toy's RL lr 1e-3 (as its other recipes) for the critic, the paper's 1:10 for the actor
  critic_lr: 1.0e-3
  ent_coef: 0.01   # also sets the χ² weight, 1/(4·0.01) = 25 (the authors'; the paper gives none)
  expert_q: agent_actions   # expert row i with agent row i's action (the authors'); or soft_value
rl:
  algo: sac
  lr: 1.0e-3   # paper 3e-4 (its RL table, for the benchmark tasks); the toy's other recipes' 1e-3, = critic_lr
  ent_coef: 0.01   # = method.ent_coef (fixed, not 'auto')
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
