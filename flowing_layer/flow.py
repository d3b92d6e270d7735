"""The flowing-layer (FL) map with finite layer thickness ``eps``.

One action (U or W, any sense and axis angle) is, in its local frame
``X = p.D``, ``Y = p_y``, ``Z = p.a`` (``D`` the downstream end of the free
surface, ``a`` the rotation axis, see :class:`pwi_geom.Protocol`), the steady
planar flow of Zaman et al., Nat. Commun. 9, 3122 (2018): bulk velocity
``(Y, -X)`` (rigid rotation), layer velocity ``((delta + Y)/eps^2, X Y / delta)``
in ``-delta <= Y <= 0``, ``Z`` constant.  Every particle moves on a closed
streamline, so the flow for any duration is computed in closed form (a phase
shift on the streamline, no time step), vectorised with numba.

Two layer interfaces:

* ``interface="paper"`` (default): ``delta = eps sqrt(1 - X^2 - Z^2)``, the
  paper's model.  Every layer transit takes ``eps pi``.  Not exactly
  area-preserving (see :func:`jacobian_det` and ``docs/flowing_layer.md``).
* ``interface="balanced"``: ``delta = eps sqrt(1 - X^2 - Z^2)/sqrt(1+eps^2)``
  (the flux-balanced thickness) with the layer velocity
  ``((delta + y)/eps^2, -y (d delta/dx)/eps^2)`` from the stream function
  ``(delta y + y^2/2)/eps^2``, the formula that gives the paper's
  ``x y / delta`` for the paper's ``delta``.  It is divergence-free, the layer
  and bulk fluxes balance, and every action is exactly area-preserving.  It
  is the conservative flow below with thickness ``eps/sqrt(1 + eps^2)``; each
  transit takes ``eps pi sqrt(1 + eps^2)``.  (Keeping ``x y / delta``
  literally with the thinner layer would not be divergence-free: its
  divergence is ``x eps / (sqrt(1 + eps^2) sqrt(1 - x^2 - z^2))``, and its
  action is not area-preserving; see ``docs/flowing_layer.md``.)
* ``interface="conservative"``: the paper's ``delta`` with the layer velocity
  multiplied by ``1 - eps^2``.  The layer and bulk stream functions then agree
  on the interface, the normal velocity is continuous and every action is
  exactly area-preserving; each transit takes ``eps pi / (1 - eps^2)``.

The thickness coefficient and layer-velocity factor of each interface are
:func:`flowing_layer.layer_coefficients`; every function here runs on the
cached :class:`flowing_layer.FlowModel` of its (protocol, eps, interface).

A reference integrator (:func:`reference_flow`, the paper's RK4 in the layer
and semi-implicit Euler in the bulk) exists to validate the closed form.
"""

from __future__ import annotations

import math

import numpy as np
from pwi_geom import renamed

from . import _kernels as K
from .model import _coefficients, flow_model
from .validation import (INTERFACES, check_action, check_duration, check_eps, check_interface, check_n,
                         check_points_in, check_protocol)

__all__ = ["flow", "in_layer", "fl_map", "fl_half_map", "fl_inverse", "reference_flow",
           "reference_map", "layer_thickness", "layer_transit_time", "jacobian", "jacobian_det",
           "PAPER_DT"]

#: The paper's time step, ``dt = 5e-5 T`` with ``T = 2 pi``.
PAPER_DT = 5e-5 * 2 * math.pi


def _ret(out, was_1d):
    return out[0] if was_1d else out


def _checked(points, protocol, eps, interface):
    """The model of ``(protocol, eps, interface)`` and the checked points: ``(model, array, was_1d)``."""
    check_protocol(protocol)
    eps = check_eps(eps)
    iface = check_interface(interface)
    pts, was_1d = check_points_in(points, "half_ball"), np.ndim(points) == 1
    return flow_model(protocol, eps, INTERFACES[iface]), pts, was_1d


def flow(points, protocol, action, eps, duration, *, interface="paper", parallel=None):
    """Advance points by the steady flow of one action for a given time.

    Parameters
    ----------
    points : array_like, shape (3,) or (n, 3)
        Points of the lower half ball (``|p| <= 1``, ``y <= 0``).
    protocol : pwi_geom.Protocol
        Supplies the axis, sense and downstream direction of the action.
    action : {"U", "W"}
    eps : float
        Layer thickness, ``0 <= eps < 0.5``.
    duration : float
        Time (units of ``1/omega``, i.e. the rotation angle in radians), ``>= 0``;
        any value, not only the action's angle.
    interface : {"paper", "balanced", "conservative"}
    parallel : bool or None
        Force the parallel (``True``) or serial numba kernel; ``None`` picks
        parallel for large inputs.

    Returns
    -------
    ndarray, same shape as ``points``

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol
    >>> p = Protocol(57, 57)
    >>> x = np.array([0.3, -0.5, 0.2])
    >>> y = flow(x, p, "U", 0.15, 1.0)
    >>> bool(np.allclose(flow(y, p, "U", 0.15, 0.0), y))
    True
    >>> flow(x, p, "U", 0.6, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: eps (layer thickness) must be in [0, 0.5), got 0.6
    """
    k = check_action(action)
    t = check_duration(duration)
    model, pts, was_1d = _checked(points, protocol, eps, interface)
    out = model.flow(pts, k, t, parallel=parallel, validate=False)
    return _ret(out, was_1d)


def in_layer(points, protocol, action, eps, *, interface="paper"):
    """Whether points lie in the flowing layer ``-delta <= y <= 0`` of an action.

    Examples
    --------
    >>> from pwi_geom import Protocol
    >>> in_layer([[0.0, -0.1, 0.0], [0.0, -0.2, 0.0]], Protocol(57, 57), "U", 0.15).tolist()
    [True, False]
    """
    k = check_action(action)
    model, pts, was_1d = _checked(points, protocol, eps, interface)
    out = model.in_layer(pts, k, validate=False)
    return out[0] if was_1d else out


def layer_thickness(points, eps, *, interface="paper"):
    """``delta(x, z) = c sqrt(1 - x^2 - z^2)`` at the horizontal position of each point (same for U and W).

    ``c`` is the thickness coefficient of the interface, :func:`flowing_layer.layer_coefficients`.

    Examples
    --------
    >>> float(layer_thickness([0.0, -0.5, 0.0], 0.15))
    0.15
    """
    eps = check_eps(eps)
    iface = check_interface(interface)
    pts, was_1d = check_points_in(points, "half_ball"), np.ndim(points) == 1
    s2 = np.clip(1.0 - pts[:, 0] ** 2 - pts[:, 2] ** 2, 0.0, None)
    d = _coefficients(eps, iface).thickness * np.sqrt(s2)
    return d[0] if was_1d else d


def layer_transit_time(a, z, eps, *, interface="paper"):
    """Time spent in the layer by the streamline entering at ``X = -a`` in the slice ``Z = z``.

    Paper interface: ``eps * pi`` for every streamline; conservative:
    ``eps pi / (1 - eps^2)``; balanced: ``eps pi sqrt(1 + eps^2)``.

    Examples
    --------
    >>> import math
    >>> round(layer_transit_time(0.4, 0.1, 0.15) / (0.15 * math.pi), 12)
    1.0
    """
    eps = check_eps(eps)
    iface = check_interface(interface)
    from .validation import check_real

    z = check_real(z, "z", -1.0, 1.0)
    a = check_real(a, "a", 0.0, 1.0, lo_open=False, hi_open=False)
    R0sq = 1.0 - z ** 2
    if not (a * a <= R0sq):
        raise ValueError(f"a must satisfy 0 <= a <= sqrt(1 - z^2) = {math.sqrt(max(R0sq, 0)):.6g}, got {a!r}")
    e, kap = _coefficients(eps, iface)
    return e * math.pi / kap


@renamed(n="iterations")
def fl_map(points, protocol, eps, iterations=1, *, interface="paper", parallel=None):
    """``iterations`` full iterations (``n``) ``f = W o U`` of the FL model.

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol, forward
    >>> p = Protocol(57, 57)
    >>> x = np.array([[0.6, -0.7, 0.3]]); x /= np.linalg.norm(x)
    >>> bool(np.allclose(fl_map(x, p, 0.0, 3), forward(x, p, 3)))
    True
    """
    n = iterations
    n = check_n(n)
    model, pts, was_1d = _checked(points, protocol, eps, interface)
    out = model.map(pts, n, parallel=parallel, validate=False)
    return _ret(out, was_1d)


def fl_half_map(points, protocol, eps, *, interface="paper", parallel=None):
    """The half iteration (action U alone for ``theta_z``)."""
    check_protocol(protocol)
    return flow(points, protocol, "U", eps, protocol.actions[0].theta, interface=interface,
                parallel=parallel)


@renamed(n="iterations")
def fl_inverse(points, protocol, eps, iterations=1, *, interface="paper", parallel=None):
    """``f^-n``: the flow run backwards (``U^-1 o W^-1`` per iteration).

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol
    >>> p = Protocol(45, 45)
    >>> x = np.array([[0.2, -0.6, -0.3]])
    >>> bool(np.allclose(fl_inverse(fl_map(x, p, 0.15, 5), p, 0.15, 5), x))
    True
    """
    n = iterations
    n = check_n(n)
    model, pts, was_1d = _checked(points, protocol, eps, interface)
    out = model.inverse(pts, n, parallel=parallel, validate=False)
    return _ret(out, was_1d)


def _check_dt(dt) -> float:
    dt = check_duration(dt, "dt")
    if dt <= 0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    return dt


def _reference_input(points, protocol, eps, interface):
    """:func:`_checked` for the reference integrator, which needs a layer (eps > 0)."""
    if check_eps(eps) == 0.0:
        raise ValueError("eps must be > 0 for the reference integrator (the eps = 0 layer has zero thickness)")
    return _checked(points, protocol, eps, interface)


def reference_flow(points, protocol, action, eps, duration, *, dt=PAPER_DT, interface="paper",
                   parallel=None):
    """The paper's fixed-step integrator for one action.

    RK4 in the layer, semi-implicit (symplectic) Euler in the bulk, chosen by
    the particle's position at the start of each step; the field at the RK4
    stages is the piecewise field.  The step is ``duration / ceil(duration / dt)``
    (``<= dt``) so that the total time is exact.  Default ``dt = 5e-5 * 2 pi``.

    Examples
    --------
    >>> import numpy as np
    >>> from pwi_geom import Protocol
    >>> p = Protocol(57, 57)
    >>> x = np.array([[0.1, -0.7, 0.2]])
    >>> err = np.abs(reference_flow(x, p, "U", 0.15, 1.0) - flow(x, p, "U", 0.15, 1.0)).max()
    >>> bool(err < 1e-3)
    True
    """
    k = check_action(action)
    t = check_duration(duration)
    dt = _check_dt(dt)
    m, pts, was_1d = _reference_input(points, protocol, eps, interface)
    e, kap = m.thickness, m.velocity_factor
    out = K.run_reference(pts, m.frames[[k]], np.array([t]), e, e, kap, dt, parallel=parallel)
    return _ret(out, was_1d)


@renamed(n="iterations")
def reference_map(points, protocol, eps, iterations=1, *, dt=PAPER_DT, interface="paper", parallel=None):
    """``iterations`` full iterations (``n``) with the reference integrator."""
    n = iterations
    dt = _check_dt(dt)
    n = check_n(n)
    m, pts, was_1d = _reference_input(points, protocol, eps, interface)
    seq = np.tile([0, 1], n)
    e, kap = m.thickness, m.velocity_factor
    out = K.run_reference(pts, m.frames[seq], m.theta[seq], e, e, kap, float(dt), parallel=parallel)
    return _ret(out, was_1d)


@renamed(n="iterations")
def jacobian(points, protocol, eps, iterations=1, *, action=None, duration=None, interface="paper", h=1e-6):
    """Central-difference Jacobian (n, 3, 3) of ``f^n`` (or of one action's flow).

    With ``action`` given, differentiates ``flow(., action, eps, duration)``
    (``duration`` defaults to the action's angle); otherwise ``f^n``.
    Meaningless where the stencil straddles the layer-bulk interface of a
    start or end point.
    """
    n = iterations
    model, pts, was_1d = _checked(points, protocol, eps, interface)
    m = pts.shape[0]
    st = np.concatenate([pts[:, None, :] + h * np.eye(3)[None], pts[:, None, :] - h * np.eye(3)[None]],
                        axis=1).reshape(-1, 3)
    st = np.ascontiguousarray(st)
    if action is not None:
        k = check_action(action)
        t = protocol.actions[k].theta if duration is None else check_duration(duration)
        img = model.flow(st, k, t, parallel=False, validate=False)
    else:
        n = check_n(n)
        img = model.map(st, n, parallel=False, validate=False)
    img = img.reshape(m, 6, 3)
    J = (img[:, :3, :] - img[:, 3:, :]).transpose(0, 2, 1) / (2 * h)
    return J[0] if was_1d else J


@renamed(n="iterations")
def jacobian_det(points, protocol, eps, iterations=1, **kw):
    """Determinant of :func:`jacobian` (area/volume scaling of the map)."""
    n = iterations
    return np.linalg.det(jacobian(points, protocol, eps, n, **kw))
