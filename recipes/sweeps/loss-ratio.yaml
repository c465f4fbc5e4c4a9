# The paper's ablation on λ_MSE and λ_BCE (Fig. 7): DIFO on PointMaze and Walker at the
# paper's six settings, (λ_MSE, λ_BCE) = (1, 0) MSE only, (1, 10^-3), (1, 10^-2), (1, 10^-1),
# (1, 1) and (0, 1) BCE only; 1:0.1 is PointMaze's default, 1:0.01 Walker's. `difo report`
# compares each point with its curve of Fig. 7 (the defaults with Fig. 3), 3 seeds.
format_version: 1
name: loss-ratio
recipes: [../pointmaze/difo.yaml, ../walker/difo.yaml]
variants:
  - {method.mse_weight: 1.0, method.bce_weight: 0.0}
  - {method.mse_weight: 1.0, method.bce_weight: 0.001}
  - {method.mse_weight: 1.0, method.bce_weight: 0.01}
  - {method.mse_weight: 1.0, method.bce_weight: 0.1}
  - {method.mse_weight: 1.0, method.bce_weight: 1.0}
  - {method.mse_weight: 0.0, method.bce_weight: 1.0}
seeds: [0, 1, 2]
