"""Reward models: discriminators and the maps of observations into them."""
