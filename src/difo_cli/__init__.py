"""difo: an experiment runner for imitation learning from observation (LfO)."""

__version__ = "0.1.0"
