# The paper's ablation on the number of denoising-step samples per reward: DIFO on PointMaze and Walker with
# n = 1, 2, 5, 10 samples of t averaged into each reward (Fig. 8; `difo report` compares each
# with its curve there, n = 1 with Fig. 3), 3 seeds.
format_version: 1
name: reward-samples
recipes: [../pointmaze/difo.yaml, ../walker/difo.yaml]
grid:
  method.n_reward_samples: [1, 2, 5, 10]
seeds: [0, 1, 2]
