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

__all__ = ["__version__", "atlas", "cli", "periodic", "reproduce"]

_SUBPACKAGES = ("atlas", "cli", "periodic", "reproduce")


def __getattr__(name):
    """The application's subpackages as attributes (``tumbler.atlas``),
    imported on first use so that ``tumbler --help`` stays fast."""
    if name in _SUBPACKAGES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
