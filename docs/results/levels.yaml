# Random levels of the tasks whose results sit in more than one folder here (a task's own folder's
# levels.yaml wins over these). A uniform-random policy over 50 episodes, env seeds 1000-1049:
#   python benchmarks/random_level.py pointmaze --episodes 50 --seed 1000: success 0.000, return 69.0 ± 76.3
#   python benchmarks/random_level.py pointmaze-umaze --episodes 50 --seed 1000: success 0.020, return 52.8 ± 36.5
pointmaze: {random: 0.0}
pointmaze-umaze: {random: 0.02}
