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
from pwi_geom import renamed
from flowing_layer import INTERFACES, check_eps, check_interface, flow_model
from pwi_geom import check_int, check_real

from . import _kernels as K
from ._rng import tracer_keys

__all__ = ["DEFAULT_DIAMETER", "StochasticModel", "TracerState", "rms_from_diffusivity",
           "diffusivity_from_rms", "check_diameter"]

DEFAULT_DIAMETER = 1.89 / 70
"""Default particle diameter (glass beads of the experiment, 1.89 mm, R = 70 mm)."""

MAX_RMS = 0.25


def _number(x, name):
    return check_real(x, name, what="a finite real number")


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
        start = check_int(start, "start (index of the first tracer)", 0)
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
    return check_int(seed, "seed", 0)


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

    Attributes
    ----------
    packed : pwi_geom.PackedActions
        The protocol's float geometry (``Protocol.packed``), for the eps = 0 kernels.
    flow_model : flowing_layer.FlowModel or None
        The precompiled flowing-layer model (eps > 0): flow, layer test and
        map, with the interface's thickness rule.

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
        from pwi_geom import check_protocol

        check_protocol(protocol)
        self.protocol = protocol
        self.eps = check_eps(eps)
        self.diameter = check_diameter(diameter)
        if radial is None:
            radial = "fixed" if self.eps == 0 else "free"
        if radial not in ("fixed", "free"):
            raise ValueError(f"radial must be 'fixed' or 'free', got {radial!r}")
        self.radial = radial
        self.mode = 0 if radial == "fixed" else 1
        self.interface = INTERFACES[check_interface(interface)]
        self.substeps = check_int(substeps, "substeps", 2)
        self.parallel = bool(parallel)
        self.packed = protocol.packed
        self.flow_model = flow_model(protocol, self.eps, self.interface) if self.eps > 0 else None

    def describe(self) -> dict:
        return {"eps": self.eps, "diameter": self.diameter, "radial": self.radial,
                "interface": self.interface, "substeps": self.substeps}

    @renamed(n_iter="iterations")
    def advance(self, state: TracerState, iterations: int = 1) -> None:
        """Advance ``state`` (in place) by ``iterations`` iterations."""
        n_iter = check_int(iterations, "iterations", 0)
        if n_iter == 0:
            return
        if self.eps == 0:
            pk = self.packed
            K.make_advance_pwi(self.parallel)(state.positions, state.keys, state.counters,
                                              state.passes, pk.geo, pk.mats, pk.theta,
                                              pk.sigma, self.diameter, self.mode, int(n_iter))
        else:
            state.positions = np.ascontiguousarray(state.positions, dtype=float)
            theta = self.flow_model.theta
            for _ in range(int(n_iter)):
                for a in (0, 1):
                    if theta[a] > 0:
                        self._fl_action(state, a, float(theta[a]))
        state.iteration += int(n_iter)

    @renamed(n_iter="iterations")
    def advance_observed(self, state: TracerState, regions, recorder, iterations: int, labels=None) -> None:
        """eps = 0 with disc regions: advance ``state`` by ``n_iter`` iterations
        and observe the member labels after each one with ``recorder`` (a
        :class:`~diffusion.SojournRecorder`), in one compiled pass per tracer;
        ``labels[:, t]`` (t = recorder time) are filled if given.  Identical
        to :meth:`advance` followed by ``regions.classify`` and
        ``recorder.observe`` each iteration (tested)."""
        n_iter = iterations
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
        pk = self.packed
        K.fused_pwi_discs(state.positions, state.keys, state.counters, state.passes, pk.geo, pk.mats,
                          pk.theta, pk.sigma, self.diameter, self.mode, n_iter,
                          regions.disc_centers, regions.disc_cos, recorder.set_of, recorder.successor,
                          recorder.state, recorder.time_in, recorder.visits, recorder.hist, recorder.sums,
                          recorder.hops, recorder.transitions, lab, rec)
        if rec:
            labels[:, t0:] = lab
        recorder.t += n_iter
        state.iteration += n_iter

    def in_layer(self, points, action="U") -> np.ndarray:
        """Whether points (n, 3) are in the flowing layer of ``action`` ("U", "W",
        0 or 1): ``flowing_layer.FlowModel.in_layer`` of the model (eps > 0)."""
        if self.flow_model is None:
            raise ValueError("in_layer needs eps > 0 (at eps = 0 the layer is the free surface)")
        return self.flow_model.in_layer(np.ascontiguousarray(points, dtype=float).reshape(-1, 3), action)

    def _fl_action(self, state, a, theta):
        fm = self.flow_model
        dt = self.eps * math.pi / self.substeps
        nsub = max(1, int(math.ceil(theta / dt - 1e-12)))
        h = theta / nsub
        kick = K.make_kick_rows(False)
        if state.in_layer is None:
            state.in_layer = fm.in_layer(state.positions, a, validate=False)
        was = state.in_layer
        # A kick at the exit can put a particle back inside the lens, from which
        # it leaves again a sub-step later: that is the same pass, not a new one.
        # ``armed`` is cleared by a kick that lands in the layer and set again
        # once the particle is seen in the bulk, so each pass is kicked once
        # whatever the number of sub-steps.
        armed = np.ones(len(was), dtype=bool)
        for _ in range(nsub):
            state.positions = fm.flow(state.positions, a, h, parallel=self.parallel, validate=False)
            now = fm.in_layer(state.positions, a, validate=False)
            exited = was & ~now & armed
            if np.any(exited):
                kick(state.positions, exited, state.keys, state.counters, state.passes,
                     self.diameter, self.mode)
                now[exited] = fm.in_layer(state.positions[exited], a, validate=False)
            armed = ~now | (armed & ~exited)
            was = now
        state.in_layer = was

    def map_deterministic(self, unit_vectors):
        """One iteration of the deterministic map on unit vectors (successors of islands)."""
        import pwi_geom

        pts = np.asarray(unit_vectors, dtype=float).reshape(-1, 3)
        if self.eps == 0:
            return pwi_geom.forward(pts, self.protocol, 1)
        out = np.asarray(self.flow_model.map(pts * 0.9, 1), dtype=float)
        return out / np.linalg.norm(out, axis=1, keepdims=True)
