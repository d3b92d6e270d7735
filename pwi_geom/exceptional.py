"""The exceptional set: forward images of the cuts as exact great-circle arcs.

The paper seeds "blue" tracers on the U cut and "red" tracers on the W cut and
iterates them; their closure is the exceptional set, whose complement is the
union of the cells.  Here the cuts themselves are pushed forward exactly:
each arc (shorter than pi) is split where it crosses a cut and its pieces are
moved by their isometries.  As in the paper, "blue" is seeded on the U cut at
time 0 and "red" on the W cut at time 1/2 (after U); both are recorded at
integer times (stroboscopic): blue is ``f^k(U cut)`` for ``k = 0..N``, red is
``f^k(W(W cut))`` for ``k = 0..N-1`` (times ``1..N``).  Both lie in the
exceptional set (the W cut at time 1/2 is the discontinuity of ``f``'s second
half; the W cut itself drawn at integer times is not).

An arc is treated as a closed set moved with its interior: an arc endpoint
lying exactly on a cut travels with its arc (a set of measure zero on the
arc; the pointwise map is in :mod:`pwi_geom.pwi_map`).

Examples
--------
>>> from pwi_geom import Protocol
>>> ex = exceptional_set(Protocol(90, 90), 4)
>>> len(ex["blue"]) > 0 and len(ex["red"]) > 0
True
"""

from __future__ import annotations

import math

import numpy as np

from .predicates import LazyVec, exact_cross, orient, side
from .vocabulary import renamed
from .validation import check_int

__all__ = ["Arc", "exceptional_set", "push_arcs", "cut_arcs", "exceptional_points"]

_EP = 1.0e-15
_ROUND = 1.0e-15


def _rot(v: LazyVec, M_f, M_x) -> LazyVec:
    a = v.approx
    w = (M_f[0] * a[0] + M_f[1] * a[1] + M_f[2] * a[2],
         M_f[3] * a[0] + M_f[4] * a[1] + M_f[5] * a[2],
         M_f[6] * a[0] + M_f[7] * a[1] + M_f[8] * a[2])

    def thunk():
        e = v.exact
        return tuple(M_x[i][0] * e[0] + M_x[i][1] * e[1] + M_x[i][2] * e[2] for i in range(3))

    return LazyVec(w, v.err + _EP + _ROUND, thunk=thunk)


def _cross_lazy(a: LazyVec, b: LazyVec) -> LazyVec:
    x, y = a.approx, b.approx
    c = (x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0])
    r = math.sqrt(c[0] ** 2 + c[1] ** 2 + c[2] ** 2)
    e = a.err + b.err + 4e-16
    if r <= 2 * e:
        # direction not determined in float: take it exactly
        return LazyVec.from_exact(exact_cross(a.exact, b.exact))
    err = 2 * e / (r - e) + 4e-16
    return LazyVec((c[0] / r, c[1] / r, c[2] / r), err,
                   thunk=lambda: exact_cross(a.exact, b.exact))


class Arc:
    """A great-circle arc from ``P`` to ``Q`` (length < pi) on the circle
    with unit normal ``g`` oriented so that ``det(g, P, Q) > 0``."""

    __slots__ = ("P", "Q", "g")

    def __init__(self, P: LazyVec, Q: LazyVec, g: LazyVec):
        self.P, self.Q, self.g = P, Q, g

    @renamed(n="points")
    def sample(self, points: int = 16) -> np.ndarray:
        """``points`` float points along the arc, shape (points, 3)."""
        P, Q = np.array(self.P.approx), np.array(self.Q.approx)
        om = math.acos(max(-1.0, min(1.0, float(P @ Q))))
        if om < 1e-12:
            return np.array([P, Q])
        t = np.linspace(0, 1, points)[:, None]
        return (np.sin((1 - t) * om) * P + np.sin(t * om) * Q) / math.sin(om)

    def length(self) -> float:
        P, Q = np.array(self.P.approx), np.array(self.Q.approx)
        return math.acos(max(-1.0, min(1.0, float(P @ Q))))

    def exact(self):
        """Exact endpoints and normal (rays)."""
        return self.P.exact, self.Q.exact, self.g.exact


def cut_arcs(protocol, which: str = "U") -> list[Arc]:
    """The cut of action ``which`` as two exact arcs (axis end to mid, mid to
    the other axis end)."""
    ex = protocol.exact_actions[0 if which == "U" else 1]
    if ex.identity:
        return []
    K = protocol.field
    a = ex.axis
    ct, st = K.cos_deg(ex.theta_deg), K.sin_deg(ex.theta_deg)
    q = tuple(-ct * ex.downstream[i] + ex.sigma * st * ex.E[i] for i in range(3))
    A = LazyVec.from_exact(a)
    mA = LazyVec.from_exact(tuple(-x for x in a))
    Qv = LazyVec.from_exact(q)
    g = LazyVec.from_exact(exact_cross(a, q))
    return [Arc(A, Qv, g), Arc(Qv, mA, g)]


def _float_mat(M):
    return tuple(float(M[i][j]) for i in range(3) for j in range(3))


def push_arcs(protocol, arcs: list[Arc], which: str) -> list[Arc]:
    """Image of arcs under one action (exact splitting at the cut)."""
    ex = protocol.exact_actions[0 if which == "U" else 1]
    if ex.identity:
        return list(arcs)
    n = LazyVec.from_exact(ex.cut_normal)
    mats = [(_float_mat(ex.rotation), ex.rotation), (_float_mat(ex.flipped), ex.flipped)]
    out = []
    for arc in arcs:
        sP, sQ = side(n, arc.P), side(n, arc.Q)
        if sP * sQ < 0:
            X = _cross_lazy(arc.g, n)
            if orient(arc.g, arc.P, X) < 0:
                X = -X
            first = 0 if sP > 0 else 1
            for (A, B), piece in (((arc.P, X), first), ((X, arc.Q), 1 - first)):
                Mf, Mx = mats[piece]
                out.append(Arc(_rot(A, Mf, Mx), _rot(B, Mf, Mx), _rot(arc.g, Mf, Mx)))
        else:
            piece = 0 if (sP > 0 or sQ > 0) else 1
            Mf, Mx = mats[piece]
            out.append(Arc(_rot(arc.P, Mf, Mx), _rot(arc.Q, Mf, Mx), _rot(arc.g, Mf, Mx)))
    return out


@renamed(n_iter="iterations")
def exceptional_set(protocol, iterations: int, progress: bool = False) -> dict:
    """Blue arcs ``f^k(U cut)``, ``k = 0..iterations``, and red arcs
    ``f^k(W(W cut))``, ``k = 0..iterations - 1`` (red seeded at time 1/2).

    Returns ``{"blue": [Arc, ...], "red": [Arc, ...], "iterations": iterations}``.
    """
    iterations = check_int(iterations, "iterations", 0, 100000)
    res = {}
    it = None
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(total=2 * iterations, desc="exceptional set", unit="iter")
    for color, which in (("blue", "U"), ("red", "W")):
        cur = cut_arcs(protocol, which)
        steps = iterations
        if which == "W":  # seeded at time 1/2: first record at time 1
            cur = push_arcs(protocol, cur, "W") if iterations > 0 else []
            steps = iterations - 1
            if it is not None and iterations > 0:
                it.update(1)
        allarcs = list(cur)
        for _ in range(max(steps, 0)):
            cur = push_arcs(protocol, push_arcs(protocol, cur, "U"), "W")
            allarcs.extend(cur)
            if it is not None:
                it.update(1)
        res[color] = allarcs
    if it is not None:
        it.close()
    res["iterations"] = iterations
    return res


@renamed(n_iter="iterations")
def exceptional_points(protocol, iterations: int, n_seeds: int = 2000, seed: int = 0, progress: bool = False) -> dict:
    """The paper's float picture: ``n_seeds`` tracers spread uniformly (random,
    from ``seed``) along the U cut ("blue", time 0) and the W cut ("red",
    time 1/2), iterated ``iterations`` times with the float map.

    Returns ``{"blue": (iterations + 1, n_seeds, 3), "red": (iterations, n_seeds, 3), "iterations": iterations}``
    float32 arrays of positions at integer times.  This is sampling (for
    pictures at the paper's 10,000 iterations), not the exact arcs of
    :func:`exceptional_set`.  ``progress=True`` shows a bar over the
    iterations of both colours on stderr.
    """
    from .pwi_map import _apply_action_float
    from ._kernels import forward_arrays, make_forward_kernel

    iterations = check_int(iterations, "iterations", 1, 10 ** 6)
    n_seeds = check_int(n_seeds, "n_seeds", 1, 10 ** 7)
    rng = np.random.default_rng(seed)
    kern = make_forward_kernel(True)
    arrs = forward_arrays(protocol)
    out = {}
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=2 * iterations, desc="tracers on the cuts", unit="iteration")
    for color, which in (("blue", 0), ("red", 1)):
        act = protocol.actions[which]
        if act.identity:
            out[color] = np.zeros((0, 0, 3), np.float32)  # no cut: no tracers
            continue
        # the cut: from the axis a through q = -cos(t) D + sigma sin(t) E to -a
        q = -np.cos(act.theta) * act.downstream + act.sigma * np.sin(act.theta) * act.E
        t = rng.uniform(0, np.pi, n_seeds)[:, None]
        x = np.cos(t) * act.axis + np.sin(t) * q
        if which == 1:
            x = _apply_action_float(act, x)
        steps = iterations + 1 if which == 0 else iterations
        traj = np.empty((steps, n_seeds, 3), np.float32)
        traj[0] = x
        for k in range(1, steps):
            x = kern(np.ascontiguousarray(x), 1, *arrs)
            traj[k] = x
            if bar is not None:
                bar.update(1)
        out[color] = traj
    if bar is not None:
        bar.close()
    out["iterations"] = iterations
    return out
