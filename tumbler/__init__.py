"""tumbler: the application layer on the three model packages.

``pwi_geom`` (the exact piecewise isometry, eps = 0), ``flowing_layer``
(the continuum model of layer thickness eps) and ``diffusion`` (collisional
diffusion, residence-time studies) are libraries; this package holds what is
built on them: the ``tumbler`` command line (:mod:`tumbler.cli`) and the
reproduction of the figures of Zaman et al., *Persistent structures in a
three-dimensional dynamical system with flowing and non-flowing regions*,
Nat. Commun. 9, 3122 (2018) (:mod:`tumbler.reproduce`).
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
