"""RL backends (SB3, composed, not forked) and how they receive learned rewards."""
