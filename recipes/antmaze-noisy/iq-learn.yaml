# IQ-Learn (state-only) on AntMaze with action noise σ 0.5 (paper appendix), the paper's IQ-Learn
# settings (official notes §3.8: one critic); policy [512]×3 (§5.1); 3M env steps.
# The SAC agent is built with method.critic_lr, method.ent_coef and method.batch_size in place of
# rl.lr, rl.ent_coef and rl.batch_size (kept equal below); the actor runs at method.actor_lr.
format_version: 1
name: antmaze-noisy-iq-learn
task: antmaze-noisy   # paper AntMaze_UMaze-v4, 70-step demos; its Dense variant, 700 steps (authors')
demos: {dataset: difo/antmaze/expert.npz, n_trajectories: 100}
method:
  name: iq-learn
  batch_size: 256
  actor_lr: 3.0e-5
  critic_lr: 3.0e-4
  ent_coef: 0.01   # also sets the χ² weight, 1/(4·0.01) = 25 (the authors'; the paper gives none)
  expert_q: agent_actions   # expert row i with agent row i's action (the authors'); or soft_value
rl:
  algo: sac
  lr: 3.0e-4
  ent_coef: 0.01   # = method.ent_coef (fixed, not 'auto')
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  net_arch: [512, 512, 512]
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 3000000}
eval: {every: 10000, episodes: 20}
seeds: [0, 1, 2, 3, 4]
device: auto
