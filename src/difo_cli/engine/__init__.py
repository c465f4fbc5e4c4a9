"""The training engine every method shares: the trainer's interface, its schedule and records,
the online loop, how rewards reach the agent, and resume points."""
