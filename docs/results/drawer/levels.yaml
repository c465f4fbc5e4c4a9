# A uniform-random policy over 50 episodes (benchmarks/random_level.py drawer --episodes 50 --seed 1000): success 0.120, return 81.2 ± 210.3. The expert's level comes from the demos.
random: 0.12
