"""Compiling numba kernels in several option variants with ``cache=True``.

numba's on-disk cache indexes a kernel by its module, qualified name and
source line, not by its compile options: two variants of one function
(``parallel=True`` and ``parallel=False``) share one cache entry, and the
variant compiled first is loaded for both (measured: a "parallel" kernel ran
on one thread).  :func:`njit_variant` compiles a copy of the function whose
qualified name encodes the options, so each variant has its own cache entry.
"""

from __future__ import annotations

import types

__all__ = ["njit_variant"]


def njit_variant(func, **options):
    """``numba.njit(**options)(func)`` with a cache entry per option set."""
    import numba

    tag = "_".join(f"{k}{int(v) if isinstance(v, bool) else v}" for k, v in sorted(options.items())
                   if k in ("parallel", "fastmath", "nogil", "error_model", "boundscheck"))
    f = types.FunctionType(func.__code__, func.__globals__, func.__name__, func.__defaults__,
                           func.__closure__)
    f.__kwdefaults__ = func.__kwdefaults__
    f.__module__ = func.__module__
    f.__qualname__ = f"{func.__qualname__}__{tag}" if tag else func.__qualname__
    f.__doc__ = func.__doc__
    return numba.njit(**options)(f)
