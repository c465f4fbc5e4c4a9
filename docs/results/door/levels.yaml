# Reference levels for `difo plot docs/results/door`: a uniform-random policy's success over 50
# episodes (env seeds 1000-1049; return -45.9 ± 0.9). The expert's level comes from the demos.
random: 0.0
