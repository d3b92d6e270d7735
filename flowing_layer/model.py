"""The precompiled flowing-layer model of one (protocol, eps, interface).

:func:`flow_model` returns a :class:`FlowModel` (cached: the same object for
the same arguments) that holds everything the compiled kernels need, computed
once: the frame of each action, the interface's thickness coefficient and
layer-velocity factor (:func:`layer_coefficients`), and the tables of
per-action constants for the forward and the backward map.  The functions of
the package (:func:`~flowing_layer.flow`, :func:`~flowing_layer.fl_map`,
:func:`~flowing_layer.fl_inverse`, sections, islands) use it; so can the
packages built on this one.

Frame of action ``k`` (0 = U, 1 = W): ``frames[k] = (D_x, D_z, a_x, a_z)``,
the horizontal components of the downstream direction ``D`` and of the
rotation axis ``a`` of :attr:`pwi_geom.Protocol.packed` (their ``y``
components are 0); a point ``p`` has canonical coordinates ``X = p.D``,
``Y = p_y``, ``Z = p.a``.  The column indices are ``F_DX, F_DZ, F_AX, F_AZ``
of ``flowing_layer._kernels`` (the per-action constants have the ``C_*``
columns there).

The interface-to-thickness rule (:func:`layer_coefficients`): the layer is
``-delta <= y <= 0`` with ``delta = c sqrt(1 - x^2 - z^2)`` and the layer
velocity is ``kap`` times the paper's,

* ``"paper"``: ``c = eps``, ``kap = 1`` (Zaman et al., Nat. Commun. 9, 3122 (2018));
* ``"conservative"``: ``c = eps``, ``kap = 1 - eps^2``;
* ``"balanced"``: ``c = e = eps / sqrt(1 + eps^2)``, ``kap = 1 - e^2`` (the
  flux-balanced thinner layer with its divergence-free velocity, which is the
  conservative flow of thickness ``e``).

Examples
--------
>>> import numpy as np
>>> from pwi_geom import Protocol
>>> import flowing_layer as fl
>>> m = fl.flow_model(Protocol(57, 57), 0.15, "balanced")
>>> m is fl.flow_model(Protocol(57, 57), 0.15, "balanced")
True
>>> round(m.thickness, 6), round(m.velocity_factor, 6)
(0.14834, 0.977995)
>>> m.frames.shape, m.theta.shape
((2, 4), (2,))
>>> x = np.array([[0.3, -0.8, 0.1]])
>>> bool(np.allclose(m.map(x, 4), fl.fl_map(x, Protocol(57, 57), 0.15, 4, interface="balanced")))
True
>>> bool(np.allclose(m.inverse(m.map(x, 4), 4), x))
True
>>> fl.layer_coefficients(0.15, "conservative")
LayerCoefficients(thickness=0.15, velocity_factor=0.9775)
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from pwi_geom import renamed

from . import _kernels as K
from .validation import INTERFACES, check_action, check_eps, check_interface, check_n, check_points_in, check_protocol

__all__ = ["FlowModel", "flow_model", "LayerCoefficients", "layer_coefficients"]


class LayerCoefficients(NamedTuple):
    """Thickness coefficient ``c`` (``delta = c sqrt(1 - x^2 - z^2)``) and layer-velocity factor ``kap``."""

    thickness: float
    velocity_factor: float


def _coefficients(eps: float, iface: int) -> LayerCoefficients:
    if INTERFACES[iface] == "balanced":
        e = eps / math.sqrt(1.0 + eps * eps)
        return LayerCoefficients(e, 1.0 - e * e)
    if INTERFACES[iface] == "conservative":
        return LayerCoefficients(eps, 1.0 - eps * eps)
    return LayerCoefficients(eps, 1.0)


def layer_coefficients(eps, interface="paper") -> LayerCoefficients:
    """The interface-to-thickness rule: ``(thickness, velocity_factor)`` of an interface.

    The layer of every action is ``-delta <= y <= 0`` with
    ``delta = thickness * sqrt(1 - x^2 - z^2)``; the layer velocity is
    ``velocity_factor`` times the paper's ``((delta + Y)/eps^2, X Y / delta)``
    written with that thickness (see the module docstring for the rule).

    Examples
    --------
    >>> layer_coefficients(0.15)
    LayerCoefficients(thickness=0.15, velocity_factor=1.0)
    >>> c, kap = layer_coefficients(0.15, "balanced")
    >>> round(c, 6), round(kap, 6)
    (0.14834, 0.977995)
    >>> layer_coefficients(0.15, "flat")
    Traceback (most recent call last):
    ...
    ValueError: interface must be one of ('paper', 'balanced', 'conservative'), got 'flat'
    """
    return _coefficients(check_eps(eps), check_interface(interface))


_ONE_SLOT = np.zeros(1, dtype=np.int64)  # the sequence of a one-slot table (never written)


def _readonly(a):
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.flags.writeable = False
    return a


class FlowModel:
    """The flowing-layer model of one (protocol, eps, interface), ready for the kernels.

    Build it with :func:`flow_model` (cached).  See the module docstring.

    Attributes
    ----------
    protocol : pwi_geom.Protocol
    eps : float
    interface : str
    iface : int
        Index of ``interface`` in :data:`flowing_layer.INTERFACES`.
    thickness, velocity_factor : float
        :func:`layer_coefficients` of ``(eps, interface)``.
    frames : ndarray (2, 4), read-only
        ``(D_x, D_z, a_x, a_z)`` of U and W.
    theta : ndarray (2,), read-only
        The actions' angles (radians; 0 for an identity action).

    Methods take points as a float array (n, 3) of the lower half ball; with
    ``validate=False`` the caller guarantees a C-contiguous float64 (n, 3)
    array of such points (no check, no copy).
    """

    __slots__ = ("protocol", "eps", "interface", "iface", "thickness", "velocity_factor", "frames", "theta",
                 "_forward", "_backward", "_single")

    def __init__(self, protocol, eps, interface="paper"):
        check_protocol(protocol)
        self.protocol = protocol
        self.eps = check_eps(eps)
        self.iface = check_interface(interface)
        self.interface = INTERFACES[self.iface]
        self.thickness, self.velocity_factor = _coefficients(self.eps, self.iface)
        pk = protocol.packed
        fr = np.empty((2, K.NFRAME))
        fr[:, K.F_DX] = pk.downstream[:, 0]
        fr[:, K.F_DZ] = pk.downstream[:, 2]
        fr[:, K.F_AX] = pk.axis[:, 0]
        fr[:, K.F_AZ] = pk.axis[:, 2]
        self.frames = _readonly(fr)
        self.theta = _readonly(pk.theta)
        self._forward = self._table(self.theta)
        self._backward = self._table(-self.theta)
        self._single = {}  # (action, duration) -> one-slot table, for repeated flow() calls

    def __repr__(self):
        return f"FlowModel({self.protocol!r}, eps={self.eps!r}, interface={self.interface!r})"

    def __reduce__(self):
        return (flow_model, (self.protocol, self.eps, self.interface))

    # -- tables -----------------------------------------------------------------
    def _table(self, durations, frames=None):
        """(frames, durations, constants) of one action slot per row."""
        dur = np.ascontiguousarray(durations, dtype=np.float64)
        pre = K.action_constants(dur, self.thickness, self.velocity_factor)
        return (self.frames if frames is None else frames), dur, pre

    def _run(self, pts, table, seq, stride=None, parallel=None):
        fr, dur, pre = table
        return K.run_table(pts, fr, dur, pre, np.ascontiguousarray(seq, dtype=np.int64), self.thickness,
                           self.velocity_factor, stride=stride, parallel=parallel)

    @staticmethod
    def _points(points, validate):
        if validate:
            return check_points_in(points, "half_ball"), np.ndim(points) == 1
        return points, False

    # -- the maps -----------------------------------------------------------------
    @renamed(n="iterations")
    def run(self, points, iterations, *, start_with_W=False, backward=False, every=None, parallel=None,
            validate=True):
        """``iterations`` iterations (``n``; ``backward``: of ``f^-1``), optionally starting with a lone W action.

        With ``every`` given, returns the positions after every ``every``
        iterations, shape ``(n // every + 1, m, 3)`` (index 0: the input, or
        the point after the lone W); otherwise the end points (m, 3).
        """
        n = iterations
        pts, was_1d = self._points(points, validate)
        n = check_n(n)
        if backward:
            seq = np.tile(np.array([1, 0], dtype=np.int64), n)
            table = self._backward
        else:
            seq = np.tile(np.array([0, 1], dtype=np.int64), n)
            table = self._forward
        if start_with_W:
            pts = self._run(pts, table, np.array([0 if backward else 1], dtype=np.int64), parallel=parallel)[-1]
        if every is not None:
            return self._run(pts, table, seq, stride=2 * int(every), parallel=parallel)
        if n == 0:
            out = pts.copy()
        else:
            out = self._run(pts, table, seq, parallel=parallel)[-1]
        return out[0] if was_1d else out

    @renamed(n="iterations")
    def map(self, points, iterations=1, *, parallel=None, validate=True):
        """``f^n`` (``f = W o U``): same as :func:`flowing_layer.fl_map`."""
        n = iterations
        return self.run(points, n, parallel=parallel, validate=validate)

    @renamed(n="iterations")
    def inverse(self, points, iterations=1, *, parallel=None, validate=True):
        """``f^-n``: same as :func:`flowing_layer.fl_inverse`."""
        n = iterations
        return self.run(points, n, backward=True, parallel=parallel, validate=validate)

    @renamed(n="iterations")
    def orbit(self, points, iterations, *, every=1, parallel=None, validate=True):
        """Positions after every ``every`` iterations, ``n`` times: (n + 1, m, 3), index 0 the input."""
        n = iterations
        return self.run(points, n * every, every=every, parallel=parallel, validate=validate)

    def flow(self, points, action, duration, *, parallel=None, validate=True):
        """One action (``"U"``, ``"W"`` or 0, 1) for a signed time ``duration``
        (:func:`flowing_layer.flow` for ``duration >= 0``; negative runs it backwards)."""
        k = action if action in (0, 1) and not isinstance(action, bool) else check_action(action)
        pts, was_1d = self._points(points, validate)
        key = (k, float(duration))
        table = self._single.get(key)
        if table is None:
            if len(self._single) >= 64:
                self._single.clear()
            table = self._single[key] = self._table(np.array([key[1]]), self.frames[k:k + 1])
        out = self._run(pts, table, _ONE_SLOT, parallel=parallel)[-1]
        return out[0] if was_1d else out

    def in_layer(self, points, action, *, validate=True):
        """Whether points lie in the layer ``-delta <= y <= 0`` of an action (:func:`flowing_layer.in_layer`)."""
        k = action if action in (0, 1) and not isinstance(action, bool) else check_action(action)
        pts, was_1d = self._points(points, validate)
        out = np.empty(pts.shape[0], dtype=np.bool_)
        f = self.frames[k]
        K._in_layer_kernel(pts, f[K.F_DX], f[K.F_DZ], f[K.F_AX], f[K.F_AZ], self.thickness, out)
        if self.eps == 0.0:
            out &= pts[:, 1] >= 0.0
        return out[0] if was_1d else out


@lru_cache(maxsize=256)
def _cached(protocol, eps, interface):
    return FlowModel(protocol, eps, interface)


def flow_model(protocol, eps, interface="paper") -> FlowModel:
    """The :class:`FlowModel` of ``(protocol, eps, interface)`` (built once, then cached).

    Raises ``TypeError``/``ValueError`` for a bad protocol, eps or interface.
    """
    check_protocol(protocol)
    return _cached(protocol, check_eps(eps), INTERFACES[check_interface(interface)])
