"""Poincare (stroboscopic) sections of the FL model, seeded as in the paper.

Tracers start on the circle where the layer interface ``y = -delta(x, z)``
meets the sphere of radius ``r`` (default 0.9).  Blue tracers are placed
there at time 0 (before the first rotation) and red tracers at the same
places at time 1/2 (after the first half iteration, i.e. they start with the
W action).  ``blue[k]`` and ``red[k]`` (``k >= 1``) are the positions at the
end of iteration ``k``; index 0 holds the seeds.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass

import numpy as np

from pwi_geom.io import atomic_write
from .model import _coefficients, flow_model
from .validation import INTERFACES, check_eps, check_int, check_interface, check_n, check_protocol

__all__ = ["Section", "section_seeds", "poincare_section", "save_section", "load_section"]

_FORMAT = "tumbler.flowing_layer.section/1"


@dataclass
class Section:
    """A computed Poincare section.

    Iterating a ``Section`` yields ``blue`` then ``red``, so
    ``blue, red = poincare_section(...)`` works.

    Attributes
    ----------
    blue, red : ndarray, float32, shape (iterations + 1, tracers, 3)
    protocol : pwi_geom.Protocol
    eps, radius : float
    interface : str
    seed : int or None
    """

    blue: np.ndarray
    red: np.ndarray
    protocol: object
    eps: float
    radius: float
    interface: str = "paper"
    seed: int | None = None

    def __iter__(self):
        yield self.blue
        yield self.red

    @property
    def iterations(self) -> int:
        return self.blue.shape[0] - 1

    @property
    def tracers(self) -> int:
        return self.blue.shape[1]

    def __repr__(self):
        return (f"Section({self.protocol!r}, eps={self.eps}, radius={self.radius}, "
                f"tracers={self.tracers}, iterations={self.iterations}, interface={self.interface!r})")


def _check_radius(radius, eps, iface):
    if isinstance(radius, bool) or not isinstance(radius, numbers.Real):
        raise TypeError(f"radius must be a real number, got {radius!r}")
    r = float(radius)
    c = _coefficients(eps, iface).thickness
    if not math.isfinite(r) or not c < r <= 1.0:
        raise ValueError(f"radius must be in ({c:.6g}, 1] (above the layer depth at the centre, "
                         f"inside the unit ball), got {radius!r}")
    return r


def _check_seed(seed):
    if seed is None:
        return None
    return check_int(seed, "seed (None or an integer)", 0)


def section_seeds(eps, radius=0.9, tracers=1000, *, interface="paper", seed=None):
    """Seed points: ``tracers`` points evenly spaced on the circle ``y = -delta``, ``|p| = radius``.

    With ``seed=None`` the angles are ``2 pi (k + 1/2) / tracers``; with an
    integer seed the whole circle is turned by a random offset from
    ``numpy.random.default_rng(seed)`` (same seed, same points).

    Examples
    --------
    >>> s = section_seeds(0.15, 0.9, 4)
    >>> s.shape
    (4, 3)
    >>> bool(np.allclose(np.linalg.norm(s, axis=1), 0.9))
    True
    """
    eps = check_eps(eps)
    iface = check_interface(interface)
    r = _check_radius(radius, eps, iface)
    n = check_n(tracers, "tracers")
    if n < 1:
        raise ValueError(f"tracers must be >= 1, got {tracers!r}")
    seed = _check_seed(seed)
    c = _coefficients(eps, iface).thickness
    rho = math.sqrt((r * r - c * c) / (1.0 - c * c))
    y = -c * math.sqrt(max(1.0 - rho * rho, 0.0))
    off = 0.5 if seed is None else float(np.random.default_rng(seed).uniform())
    psi = 2 * math.pi * (np.arange(n) + off) / n
    return np.stack([rho * np.cos(psi), np.full(n, y), rho * np.sin(psi)], axis=1)


def _progress(total, work, enabled, desc):
    if enabled is None:
        enabled = work >= 20_000_000
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="iteration")


def poincare_section(protocol, eps, *, radius=0.9, tracers=1000, iterations=500, seed=None,
                     interface="paper", progress=None, parallel=None, chunk=10):
    """Compute the paper's Poincare section (blue and red tracers).

    Parameters
    ----------
    protocol : pwi_geom.Protocol
    eps : float
        Layer thickness in ``[0, 0.5)``.
    radius : float
        Radius of the seeding sphere (default 0.9, as in the paper).
    tracers : int
        Number of tracers of each colour.
    iterations : int
        Number of full iterations (default 500).
    seed : int or None
        Turns the seed circle by a random offset (see :func:`section_seeds`).
    interface : {"paper", "balanced", "conservative"}
    progress : bool or None
        Show a tqdm progress bar (default: for runs of >= 2e7 particle-actions).
    parallel : bool or None
        Numba kernel choice (``None``: automatic).

    Returns
    -------
    Section
        With float32 arrays ``blue`` and ``red`` of shape ``(iterations + 1, tracers, 3)``.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> blue, red = poincare_section(Protocol(57, 57), 0.15, tracers=10, iterations=5)
    >>> blue.shape, red.dtype
    ((6, 10, 3), dtype('float32'))
    """
    from .validation import check_int

    chunk = check_int(chunk, "chunk", 1)
    check_protocol(protocol)
    eps = check_eps(eps)
    iface_i = check_interface(interface)
    n_it = check_n(iterations, "iterations")
    seeds = section_seeds(eps, radius, tracers, interface=interface, seed=seed)
    n = seeds.shape[0]
    blue = np.empty((n_it + 1, n, 3), dtype=np.float32)
    red = np.empty((n_it + 1, n, 3), dtype=np.float32)
    blue[0] = seeds
    red[0] = seeds
    bar = _progress(2 * n_it, 4 * n * n_it, progress, "section (blue + red)")
    try:
        cur_b = seeds.copy()
        cur_r = seeds.copy()
        model = flow_model(protocol, eps, INTERFACES[iface_i])
        if n_it >= 1:
            cur_r = model.flow(cur_r, 1, model.theta[1], parallel=parallel, validate=False)
            red[1] = cur_r
            if bar is not None:
                bar.update(1)
        done_b, done_r = 0, 1
        while done_b < n_it or done_r < n_it:
            for colour in ("b", "r"):
                done = done_b if colour == "b" else done_r
                m = min(chunk, n_it - done)
                if m <= 0:
                    continue
                cur = cur_b if colour == "b" else cur_r
                out = model.orbit(cur, m, parallel=parallel, validate=False)
                target = blue if colour == "b" else red
                target[done + 1:done + 1 + m] = out[1:]
                if colour == "b":
                    cur_b, done_b = out[-1], done_b + m
                else:
                    cur_r, done_r = out[-1], done_r + m
                if bar is not None:
                    bar.update(m)
    finally:
        if bar is not None:
            bar.close()
    return Section(blue, red, protocol, eps, float(radius), interface, _check_seed(seed))


def save_section(section, path):
    """Write a :class:`Section` to a compressed ``.npz`` file, atomically.

    Arrays ``blue`` and ``red`` (float32) plus a JSON ``meta`` string
    (protocol, eps, radius, interface, seed, format).
    """
    if not isinstance(section, Section):
        raise TypeError(f"section must be a Section, got {type(section).__name__}")
    meta = json.dumps({"format": _FORMAT, "protocol": section.protocol.to_dict(), "eps": section.eps,
                       "radius": section.radius, "interface": section.interface, "seed": section.seed,
                       "iterations": section.iterations, "tracers": section.tracers})

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, blue=section.blue.astype(np.float32, copy=False),
                                red=section.red.astype(np.float32, copy=False), meta=np.array(meta))

    return atomic_write(path, write)


def load_section(path):
    """Read a section written by :func:`save_section` (or any ``.npz`` with
    float32 ``blue``/``red`` of equal shape ``(k, n, 3)``)."""
    from pwi_geom import Protocol

    try:
        with np.load(path, allow_pickle=False) as z:
            files = set(z.files)
            if not {"blue", "red"} <= files:
                raise ValueError(f"{path}: not a section file (needs arrays 'blue' and 'red', has {sorted(files)})")
            blue, red = z["blue"], z["red"]
            meta = json.loads(str(z["meta"])) if "meta" in files else {}
    except (OSError, EOFError) as exc:
        raise ValueError(f"{path}: cannot read section file ({exc})") from exc
    except ValueError as exc:
        if "section" in str(exc):
            raise
        raise ValueError(f"{path}: malformed section file ({exc})") from exc
    if blue.ndim != 3 or blue.shape[2] != 3 or blue.shape != red.shape:
        raise ValueError(f"{path}: blue and red must have equal shape (iterations + 1, tracers, 3), "
                         f"got {blue.shape} and {red.shape}")
    pd = meta.get("protocol")
    prot = Protocol(pd["theta_z"], pd["theta_x"], pd["axis_angle"], pd["sense"]) if pd else None
    return Section(blue, red, prot, float(meta.get("eps", float("nan"))), float(meta.get("radius", float("nan"))),
                   meta.get("interface", "paper"), meta.get("seed"))
