"""Collisional diffusion and Monte Carlo residence-time studies."""

__all__: list[str] = []
