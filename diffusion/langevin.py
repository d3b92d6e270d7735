"""The stochastic model: deterministic tumbler flow plus collisional kicks.

Scheme (an exact Gaussian kick per layer pass)
---------------------------------------------
Collisions in the flowing layer make a particle diffuse with ``D ~ d^2
gammadot``.  Integrating the Brownian displacement over one transit of the
layer gives a Gaussian displacement; in this tumbler its rms is about one
particle diameter ``d`` (the scaling argument of Zaman et al., Nat. Commun.
9, 3122 (2018): the diffusivity ``~ d^2 gammadot`` acts for one transit,
``~ 1 / gammadot``).  The model applies that
displacement once per pass, as one Gaussian kick of total rms ``s``
(``E|g|^2 = s^2``; default ``s = d = 1.89/70`` in units of R):

* eps = 0 (the PWI): the pass is the jump across the free surface, and the
  kick is applied at the jump (at the downstream end of the chord); the
  point then moves on with the bed for the rest of the action (and may jump
  again).  Without kicks this is exactly the PWI map.
* eps > 0 (``flowing_layer``): the action is advanced by the closed-form
  flow in sub-steps of ``eps * pi / substeps`` (shorter than one transit,
  ``eps * pi``, so no pass is missed); a particle seen in the layer at one
  sub-step and in the bulk at the next has finished a pass and is kicked
  there.

``radial="fixed"`` kicks in the tangent plane of the tracer's shell and keeps
its radius (a large tracer riding near the wall, like the paper's at
``r = 0.9``); ``radial="free"`` kicks in 3-D.  After a kick the particle is
reflected back into the bed: at the free surface ``y -> -y``, at the wall
``r -> 2 - r``.  Use :func:`rms_from_diffusivity` to set ``s`` from a
diffusivity instead.

Random numbers: tracer ``i`` of a run with seed ``seed`` has its own stream
from ``numpy.random.SeedSequence(seed, spawn_key=(i,))``, so a tracer's path
does not depend on chunks, workers or threads.

Examples
--------
>>> import numpy as np
>>> from pwi_geom import Protocol
>>> from diffusion import StochasticModel, TracerState
>>> model = StochasticModel(Protocol(57, 57), eps=0.0)
>>> st = TracerState.at([[0.0, -0.9, 0.0]], seed=1)
>>> model.advance(st, 10)
>>> bool(np.linalg.norm(st.positions[0]) <= 1 and st.positions[0, 1] <= 0)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from flowing_layer import INTERFACES, check_eps

from . import _kernels as K
from ._rng import tracer_keys

__all__ = ["DEFAULT_DIAMETER", "StochasticModel", "TracerState", "rms_from_diffusivity",
           "diffusivity_from_rms", "check_diameter"]

DEFAULT_DIAMETER = 1.89 / 70
"""Default particle diameter (glass beads of the experiment, 1.89 mm, R = 70 mm)."""

MAX_RMS = 0.25


def _number(x, name):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(x).__name__}")
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return x


def check_diameter(d, name="diameter") -> float:
    """Validate an rms displacement per pass in ``[0, 0.25]`` (units of R)."""
    x = _number(d, name)
    if not 0 <= x <= MAX_RMS:
        raise ValueError(f"{name} (rms displacement per layer pass, units of R) must be in "
                         f"[0, {MAX_RMS}], got {x!r}")
    return x


def rms_from_diffusivity(D: float, eps: float, dims: int = 3) -> float:
    """rms displacement per pass ``sqrt(2 dims D eps pi)`` of a diffusivity ``D``
    (units ``R^2 omega``) acting for one transit ``eps * pi``.

    Examples
    --------
    >>> round(rms_from_diffusivity(diffusivity_from_rms(0.027, 0.15), 0.15), 12)
    0.027
    """
    D = _number(D, "D")
    e = check_eps(eps)
    if D < 0:
        raise ValueError(f"D must be >= 0, got {D!r}")
    if e == 0:
        raise ValueError("eps must be > 0 to convert a diffusivity (the transit time is eps * pi)")
    return math.sqrt(2 * dims * D * e * math.pi)


def diffusivity_from_rms(rms: float, eps: float, dims: int = 3) -> float:
    """Inverse of :func:`rms_from_diffusivity`."""
    s = check_diameter(rms, "rms")
    e = check_eps(eps)
    if e == 0:
        raise ValueError("eps must be > 0 to convert to a diffusivity (the transit time is eps * pi)")
    return s * s / (2 * dims * e * math.pi)


@dataclass
class TracerState:
    """State of a block of tracers: positions, random streams, pass counts.

    ``index`` holds the global tracer indices (they select the streams),
    ``counters`` how many stream words each tracer has used, ``passes`` the
    number of kicks (layer passes) so far, ``iteration`` the iterations done.

    Examples
    --------
    >>> st = TracerState.at([[0.0, -0.9, 0.0], [0.5, -0.5, 0.0]], seed=4, start=10)
    >>> st.index.tolist(), st.counters.tolist()
    ([10, 11], [0, 0])
    >>> TracerState.from_arrays(st.arrays()).index.tolist()
    [10, 11]
    """

    positions: np.ndarray
    keys: np.ndarray
    counters: np.ndarray
    passes: np.ndarray
    index: np.ndarray
    seed: int
    iteration: int = 0
    in_layer: np.ndarray | None = None

    @classmethod
    def at(cls, positions, seed: int, start: int = 0) -> "TracerState":
        """Tracers ``start, start+1, ...`` of the run ``seed`` at ``positions``,
        shape (n, 3) or (3,) for one tracer, in the bed (``|p| <= 1``, ``y <= 0``)."""
        try:
            pos = np.array(positions, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"positions must be an array of floats of shape (n, 3), got "
                            f"{type(positions).__name__}") from exc
        if pos.ndim == 1 and pos.shape == (3,):
            pos = pos[None, :]
        check_positions(pos)
        seed = check_seed(seed)
        if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or start < 0:
            raise ValueError(f"start (index of the first tracer) must be an integer >= 0, got {start!r}")
        n = pos.shape[0]
        return cls(pos, tracer_keys(seed, start, start + n), np.zeros(n, np.uint64),
                   np.zeros(n, np.int64), np.arange(start, start + n, dtype=np.int64), seed)

    def copy(self) -> "TracerState":
        return TracerState(self.positions.copy(), self.keys.copy(), self.counters.copy(),
                           self.passes.copy(), self.index.copy(), self.seed, self.iteration,
                           None if self.in_layer is None else self.in_layer.copy())

    def arrays(self) -> dict:
        d = {"positions": self.positions, "keys": self.keys, "counters": self.counters,
             "passes": self.passes, "index": self.index, "seed": np.array(self.seed),
             "iteration": np.array(self.iteration)}
        if self.in_layer is not None:
            d["in_layer"] = self.in_layer
        return d

    @classmethod
    def from_arrays(cls, d) -> "TracerState":
        return cls(np.array(d["positions"]), np.array(d["keys"]), np.array(d["counters"]),
                   np.array(d["passes"]), np.array(d["index"]), int(d["seed"]), int(d["iteration"]),
                   np.array(d["in_layer"]) if "in_layer" in d else None)


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def check_positions(pos, tol: float = 1e-9) -> None:
    """Refuse (``ValueError`` naming ``positions``) an array that is not (n, 3),
    not finite, outside the bed ``|p| <= 1, y <= 0`` or at the centre."""
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"positions must have shape (n, 3) or (3,), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("positions contain NaN or infinite coordinates")
    r = np.linalg.norm(pos, axis=1)
    if np.any(r > 1 + tol) or np.any(pos[:, 1] > tol):
        i = int(np.argmax((r > 1 + tol) | (pos[:, 1] > tol)))
        raise ValueError(f"positions must lie in the bed (|p| <= 1, y <= 0); position {i} is "
                         f"{pos[i].tolist()}")
    if np.any(r == 0):
        raise ValueError("positions must not be the centre of the sphere (its direction is undefined)")


class StochasticModel:
    """Deterministic flow of a protocol plus one Gaussian kick per layer pass.

    Parameters
    ----------
    protocol : pwi_geom.Protocol
    eps : float
        Flowing-layer thickness in ``[0, 0.5)``; 0 selects the PWI.
    diameter : float
        rms displacement per pass (units of R), ``[0, 0.25]``; default
        :data:`DEFAULT_DIAMETER`.  0 gives the deterministic model.
    radial : {"fixed", "free", None}
        Kick in the tangent plane keeping the radius, or in 3-D; ``None``:
        "fixed" for eps = 0, "free" for eps > 0.
    interface : {"paper", "balanced", "conservative"}
        Layer interface of ``flowing_layer`` (eps > 0).
    substeps : int
        Sub-steps per layer transit time (eps > 0), >= 2.
    parallel : bool
        Use the threaded (prange) eps = 0 kernel; identical results.

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol, forward
    >>> x = np.array([[0.6, -0.6, 0.2]]) / np.linalg.norm([0.6, -0.6, 0.2])
    >>> st = TracerState.at(x, seed=0)
    >>> StochasticModel(Protocol(57, 57), 0.0, diameter=0.0).advance(st, 2)
    >>> bool(np.allclose(st.positions, forward(x, Protocol(57, 57), 2)))
    True
    >>> StochasticModel(Protocol(57, 57), eps=0.15).radial
    'free'
    """

    def __init__(self, protocol, eps: float = 0.0, diameter: float = DEFAULT_DIAMETER,
                 radial: str | None = None, interface: str = "paper", substeps: int = 4,
                 parallel: bool = False):
        if not hasattr(protocol, "actions"):
            raise TypeError(f"protocol must be a pwi_geom.Protocol, got {type(protocol).__name__}")
        self.protocol = protocol
        self.eps = check_eps(eps)
        self.diameter = check_diameter(diameter)
        if radial is None:
            radial = "fixed" if self.eps == 0 else "free"
        if radial not in ("fixed", "free"):
            raise ValueError(f"radial must be 'fixed' or 'free', got {radial!r}")
        self.radial = radial
        self.mode = 0 if radial == "fixed" else 1
        if interface not in INTERFACES:
            raise ValueError(f"interface must be one of {INTERFACES}, got {interface!r}")
        self.interface = interface
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 2:
            raise ValueError(f"substeps must be an integer >= 2, got {substeps!r}")
        self.substeps = int(substeps)
        self.parallel = bool(parallel)
        acts = protocol.actions
        self._geo = np.ascontiguousarray(np.array(
            [[a.axis, a.downstream, a.sigma * a.E, a.cut_normal] for a in acts], dtype=float))
        self._mats = np.ascontiguousarray(np.array([[a.rotation, a.flipped] for a in acts], dtype=float))
        self._thetas = np.array([0.0 if a.identity else a.theta for a in acts])
        self._sigmas = np.array([float(a.sigma) for a in acts])

    def describe(self) -> dict:
        return {"eps": self.eps, "diameter": self.diameter, "radial": self.radial,
                "interface": self.interface, "substeps": self.substeps}

    def advance(self, state: TracerState, n_iter: int = 1) -> None:
        """Advance ``state`` (in place) by ``n_iter`` iterations."""
        if isinstance(n_iter, bool) or not isinstance(n_iter, (int, np.integer)) or n_iter < 0:
            raise ValueError(f"n_iter must be a non-negative integer, got {n_iter!r}")
        if n_iter == 0:
            return
        if self.eps == 0:
            K.make_advance_pwi(self.parallel)(state.positions, state.keys, state.counters,
                                              state.passes, self._geo, self._mats, self._thetas,
                                              self._sigmas, self.diameter, self.mode, int(n_iter))
        else:
            for _ in range(int(n_iter)):
                for a, name in enumerate("UW"):
                    if self._thetas[a] > 0:
                        self._fl_action(state, name, self._thetas[a])
        state.iteration += int(n_iter)

    def advance_observed(self, state: TracerState, regions, recorder, n_iter: int, labels=None) -> None:
        """eps = 0 with disc regions: advance ``state`` by ``n_iter`` iterations
        and observe the member labels after each one with ``recorder`` (a
        :class:`~diffusion.SojournRecorder`), in one compiled pass per tracer;
        ``labels[:, t]`` (t = recorder time) are filled if given.  Identical
        to :meth:`advance` followed by ``regions.classify`` and
        ``recorder.observe`` each iteration (tested)."""
        if self.eps != 0 or not regions.all_discs:
            raise ValueError("advance_observed needs eps = 0 and disc regions (regions.all_discs)")
        n_iter = int(n_iter)
        if n_iter <= 0:
            return
        t0 = recorder.t
        rec = labels is not None
        lab = labels[:, t0:] if rec else np.zeros((1, 1), np.int16)
        if rec and not lab.flags.c_contiguous:
            lab = np.ascontiguousarray(lab)
        K.fused_pwi_discs(state.positions, state.keys, state.counters, state.passes, self._geo, self._mats,
                          self._thetas, self._sigmas, self.diameter, self.mode, n_iter,
                          regions.disc_centers, regions.disc_cos, recorder.set_of, recorder.successor,
                          recorder.state, recorder.time_in, recorder.visits, recorder.hist, recorder.sums,
                          recorder.hops, recorder.transitions, lab, rec)
        if rec:
            labels[:, t0:] = lab
        recorder.t += n_iter
        state.iteration += n_iter

    def in_layer(self, points, action: str = "U") -> np.ndarray:
        """Whether points are in the flowing layer (``flowing_layer.in_layer``;
        for the known interfaces by a compiled test of the same lens, checked
        against it in the tests)."""
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
        c = {"paper": self.eps, "conservative": self.eps,
             "balanced": self.eps / math.sqrt(1 + self.eps * self.eps)}.get(self.interface)
        if c is None:
            import flowing_layer as fl

            return np.asarray(fl.in_layer(pts, self.protocol, action, self.eps,
                                          interface=self.interface), dtype=bool)
        out = np.empty(pts.shape[0], dtype=np.bool_)
        K.in_layer_rows(pts, c, out)
        return out

    def _fl_action(self, state, name, theta):
        import flowing_layer as fl

        dt = self.eps * math.pi / self.substeps
        nsub = max(1, int(math.ceil(theta / dt - 1e-12)))
        h = theta / nsub
        kick = K.make_kick_rows(False)
        if state.in_layer is None:
            state.in_layer = self.in_layer(state.positions, name)
        was = state.in_layer
        # A kick at the exit can put a particle back inside the lens, from which
        # it leaves again a sub-step later: that is the same pass, not a new one.
        # ``armed`` is cleared by a kick that lands in the layer and set again
        # once the particle is seen in the bulk, so each pass is kicked once
        # whatever the number of sub-steps.
        armed = np.ones(len(was), dtype=bool)
        for _ in range(nsub):
            state.positions = np.ascontiguousarray(
                fl.flow(state.positions, self.protocol, name, self.eps, h, interface=self.interface,
                        parallel=self.parallel),
                dtype=float)
            now = self.in_layer(state.positions, name)
            exited = was & ~now & armed
            if np.any(exited):
                kick(state.positions, exited, state.keys, state.counters, state.passes,
                     self.diameter, self.mode)
                now[exited] = self.in_layer(state.positions[exited], name)
            armed = ~now | (armed & ~exited)
            was = now
        state.in_layer = was

    def map_deterministic(self, unit_vectors):
        """One iteration of the deterministic map on unit vectors (successors of islands)."""
        import pwi_geom

        pts = np.asarray(unit_vectors, dtype=float).reshape(-1, 3)
        if self.eps == 0:
            return pwi_geom.forward(pts, self.protocol, 1)
        import flowing_layer as fl

        r = 0.9
        out = np.asarray(fl.fl_map(pts * r, self.protocol, self.eps, n=1,
                                   interface=self.interface), dtype=float)
        return out / np.linalg.norm(out, axis=1, keepdims=True)
