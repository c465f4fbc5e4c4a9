"""Diffusion building blocks (pure torch): the DDPM noise schedule and denoiser networks."""
