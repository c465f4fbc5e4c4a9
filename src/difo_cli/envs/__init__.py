"""Tasks: gymnasium environments with the paper's flat observations and fixed horizons."""
