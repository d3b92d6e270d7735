"""Flowing-layer (finite eps) model of the biaxial spherical tumbler."""

__all__: list[str] = []
