# IQ-Learn (state-only) on OpenMicrowave with the paper's IQ-Learn settings (appendix table;
# official notes §3.8: one critic), 5M env steps, policy [128, 128] (§5.1).
# The SAC agent is built with method.critic_lr, method.ent_coef and method.batch_size in place of
# rl.lr, rl.ent_coef and rl.batch_size (kept equal below); the actor runs at method.actor_lr.
format_version: 1
name: microwave-iq-learn
task: microwave
demos: {dataset: difo/microwave/expert-v0, n_trajectories: 5}
method:
  name: iq-learn
  batch_size: 256
  actor_lr: 3.0e-5
  critic_lr: 3.0e-4
  ent_coef: 0.01   # also sets the χ² weight, 1/(4·0.01) = 25 (the authors'; the paper gives none)
  expert_q: agent_actions   # expert row i with agent row i's action (the authors'); or soft_value
rl:
  algo: sac   # the paper gives no SAC settings for this task (its other recipes run the authors'
              # PPO); the authors' IQ-Learn is a SAC subclass: FetchPush's SAC block
  lr: 3.0e-4
  ent_coef: 0.01   # = method.ent_coef (fixed, not 'auto')
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  learning_starts: 100
  net_arch: [128, 128]   # the task's policy (§5.1); SAC's ReLU
  n_envs: 8
  train_freq: 8
  gradient_steps: 8
budget: {env_steps: 5000000}
eval: {every: 81920, episodes: 20}
log_every: 8192
seeds: [0, 1, 2, 3, 4]
device: auto
