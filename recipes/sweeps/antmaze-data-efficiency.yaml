# Paper Fig. 4 (data efficiency): every method on AntMaze with 200, 100, 50 and 25 of the 200
# collected demos, 3 seeds. 8 × 4 × 3 = 96 runs of 3M env steps (500k batches for BC).
#   difo sweep recipes/sweeps/antmaze-data-efficiency.yaml --jobs 2
#   difo plot 'runs/antmaze-*-n_trajectories*' --panels demos.n_trajectories --label method.name \
#       --out plots/data-efficiency
format_version: 1
name: antmaze-data-efficiency
recipes: [../antmaze/difo.yaml, ../antmaze/difo-na.yaml, ../antmaze/difo-uncond.yaml,
          ../antmaze/gaifo.yaml, ../antmaze/waifo.yaml, ../antmaze/airlfo.yaml,
          ../antmaze/bco.yaml, ../antmaze/bc.yaml]
grid:
  demos.n_trajectories: [200, 100, 50, 25]
seeds: [0, 1, 2]
