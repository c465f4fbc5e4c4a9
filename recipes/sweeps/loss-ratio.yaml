# The paper's ablation on λ_MSE and λ_BCE: DIFO on PointMaze and Walker with BCE only, MSE
# only and three ratios (the paper does not list its ratios; 1:0.1 is PointMaze's default,
# 1:0.01 Walker's), 3 seeds.
format_version: 1
name: loss-ratio
recipes: [../pointmaze/difo.yaml, ../walker/difo.yaml]
variants:
  - {method.mse_weight: 0.0, method.bce_weight: 1.0}
  - {method.mse_weight: 1.0, method.bce_weight: 0.0}
  - {method.mse_weight: 1.0, method.bce_weight: 1.0}
  - {method.mse_weight: 1.0, method.bce_weight: 0.1}
  - {method.mse_weight: 1.0, method.bce_weight: 0.01}
seeds: [0, 1, 2]
