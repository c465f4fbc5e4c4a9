# A uniform-random policy over 50 episodes (benchmarks/random_level.py carracing --episodes 50 --seed 1000): success n/a, return -26.6 ± 6.5. The expert's level comes from the demos.
random: -26.65
