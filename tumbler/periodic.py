"""Periodic protocols on the symmetry plane ``theta_z = theta_x``: an exact
enumeration of candidates and their certified verdicts (``tumbler periodic``).

The half map ``g``
------------------
Let ``M`` be the reflection of the exchange symmetry (docs, Protocol space
section 1): ``M U_t M^-1 = W_t`` and ``M W_t M^-1 = U_t``.  On the plane
``theta_z = theta_x = t``, ``g = W_t o M`` satisfies
``g o g = W_t M W_t M = W_t U_t = f``.  ``g`` has one cut (that of
``W_t``, pulled back by ``M``) and two pieces, ``R_W M`` and ``F_W M`` (``F_W``
the rotation by ``t`` followed by the half turn about the axis of W), both
orientation reversing: *rotoreflections*, with eigenvalues ``-1, e^{+-i alpha}``,
so ``cos alpha = (tr + 1) / 2``.  With ``b`` the unit normal of the mirror of
``M`` (horizontal, bisecting the downstream ends ``D_U``, ``D_W``, whose
component along the axis ``n2`` of W is ``cos^2(G/2)`` in the sense
``right`` and ``sin^2(G/2)`` in the sense ``paper``), ``tr(R M) = tr R - 2 b.Rb``
gives, with ``C = cos^2(G/2)`` (right) or ``sin^2(G/2)`` (paper):

    cos alpha = C cos t + (1 - C),      cos beta = -C cos t + (1 - C).

Conversely a pair of rotoreflection angles ``(alpha, beta)`` with
``0 < cos alpha + cos beta < 2`` gives exactly one protocol of the plane in each
sense:

    cos t = (cos alpha - cos beta) / (2 - cos alpha - cos beta)
          (tan(t/2) = sin(alpha/2) / sin(beta/2)),
    cos G = 1 - cos alpha - cos beta   (right),   cos G = cos alpha + cos beta - 1   (paper).

Swapping ``alpha`` and ``beta`` sends ``t`` to ``180 - t`` at the same ``G``,
the conjugate protocol of the half turn about ``y``, so the pairs are taken
with ``alpha <= beta`` (``t <= 90``).  ``paper (t, t, G)`` is conjugate to
``right (t, t, 180 - G)`` (a reversed action is the action by ``180 - t``,
then the mirror ``z -> -z`` and the half turn about ``y``), and indeed has the
same ``(alpha, beta)``.  All of this is tested against the float map
(``tests/test_periodic_catalogue.py``).

The family
----------
Asking both rotoreflection angles to be rational multiples of pi,
``alpha = pi a/q``, ``beta = pi b/r`` with denominators in a set ``Q``, gives a
finite list of candidates with exact algebraic angles.  The protocol's angles
are written ``acos(X)`` in the grammar of :mod:`pwi_geom.angles`, so ``cos(pi/q)``
must be a square-root expression (``q`` in 1, 2, 3, 4, 5, 6, 8, 10, 12, ...)
and short enough for the grammar's limits; a candidate the grammar refuses is
reported as such (``verdict: "not expressible"``), not decided.  Each
candidate is decided by :func:`pwi_geom.periodicity` (exact: certified
periodic, certified non-periodic with a witness, or undecided up to the
period limit).  The family is a lead, not a theorem: the catalogue is complete
for the family enumerated and claims nothing outside it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

__all__ = ["PlaneCandidate", "plane_candidates", "count_plane_candidates", "decide_candidate", "periodic_catalogue",
           "catalogue_row", "DENOMINATORS", "rotoreflection_cosines"]

#: denominators of the rotoreflection angles (multiples of pi) whose cosines are square-root expressions
DENOMINATORS = (2, 3, 4, 5, 6, 8, 10, 12)
SENSES = ("right", "paper")


def _cos_text(f: Fraction):
    """``cos(pi f)`` as a sympy radical expression."""
    import sympy

    return sympy.cos(sympy.pi * sympy.Rational(f.numerator, f.denominator)).rewrite(sympy.sqrt)


def _text(expr) -> str:
    return str(expr).replace(" ", "").replace("**", "^")


@dataclass
class PlaneCandidate:
    """One protocol of the plane ``theta_z = theta_x`` whose half map has the
    rotoreflection angles ``pi * alpha``, ``pi * beta`` (``alpha <= beta``)."""

    alpha: Fraction
    beta: Fraction
    sense: str
    theta: str           #: ``acos(...)`` (or degrees) of ``theta_z = theta_x``
    axis_angle: str      #: ``acos(...)`` (or degrees) of ``G``
    theta_deg: float
    axis_angle_deg: float
    result: dict = field(default_factory=dict)

    def protocol(self):
        from pwi_geom import Protocol

        return Protocol(self.theta, self.theta, self.axis_angle, self.sense)


def _alphas(alphas) -> tuple[Fraction, ...] | None:
    if alphas is None:
        return None
    out = []
    for a in alphas:
        try:
            f = Fraction(a) if not isinstance(a, float) else None
        except (ValueError, ZeroDivisionError):
            f = None
        if f is None or not 0 < f < 1:
            raise ValueError(f"alphas must be fractions in (0, 1) (angles in units of pi, e.g. '1/3'), got {a!r}")
        out.append(f)
    if not out:
        raise ValueError("alphas must hold at least one fraction in (0, 1)")
    return tuple(sorted(set(out)))


def count_plane_candidates(denominators=DENOMINATORS, senses=SENSES, alphas=None) -> int:
    """How many candidates :func:`plane_candidates` gives, counted with float
    cosines (no exact algebra, so a run can be estimated before it starts).

    >>> count_plane_candidates((2, 3, 4), ("right",)) == len(plane_candidates((2, 3, 4), ("right",)))
    True
    """
    only = _alphas(alphas)
    angs = sorted({Fraction(a, q) for q in denominators for a in range(1, q)} | set(only or ()))
    cos = [math.cos(math.pi * f) for f in angs]
    n = 0
    for i, a in enumerate(angs):
        if only is not None and a not in only:
            continue
        for j in range(i, len(angs)):
            s = cos[i] + cos[j]
            n += 1e-12 < s < 2 - 1e-12
    return n * len(senses)


def plane_candidates(denominators=DENOMINATORS, senses=SENSES, alphas=None) -> list[PlaneCandidate]:
    """Every protocol of the plane whose half map ``g`` has both rotoreflection
    angles rational multiples of pi with denominators in ``denominators``
    (module docstring), in each sense, sorted by ``(sense, alpha, beta)``.
    ``alphas`` (fractions of pi, optional): only the candidates whose smaller
    angle ``alpha`` is one of them, which need not have a denominator in
    ``denominators``.

    >>> [str(c.beta) for c in plane_candidates((2, 3, 4), ("right",), alphas=["1/3"])]
    ['1/3', '1/2']
    """
    import sympy

    for q in denominators:
        if isinstance(q, bool) or not isinstance(q, int) or not 1 <= q <= 60:
            raise ValueError(f"denominators must be integers in [1, 60], got {q!r}")
    for s in senses:
        if s not in SENSES:
            raise ValueError(f"sense must be one of {SENSES}, got {s!r}")
    only = _alphas(alphas)
    angs = sorted({Fraction(a, q) for q in denominators for a in range(1, q)} | set(only or ()))
    cos = {f: _cos_text(f) for f in angs}
    out = []
    for sense in senses:
        for a in angs:
            if only is not None and a not in only:
                continue
            for b in angs:
                if a > b:
                    continue
                ca, cb = cos[a], cos[b]
                s = float(ca + cb)
                if not 1e-12 < s < 2 - 1e-12:
                    if abs(s) <= 1e-12 and sympy.simplify(ca + cb) != 0:  # pragma: no cover
                        raise ArithmeticError("a sum of cosines within 1e-12 of 0")
                    continue  # G would be 0 or 180 (cos a + cos b = 0 exactly: a + b = 1)
                ct = (ca - cb) / (2 - ca - cb)
                cg = (1 - ca - cb) if sense == "right" else (ca + cb - 1)
                ctf, cgf = float(ct), float(cg)
                out.append(PlaneCandidate(a, b, sense, f"acos({_text(ct)})", f"acos({_text(cg)})",
                                          math.degrees(math.acos(ctf)), math.degrees(math.acos(cgf))))
    return out


def rotoreflection_cosines(protocol):
    """Float ``(cos alpha, cos beta)`` of the two pieces of the half map
    ``g = W o M`` of a protocol of the plane (for checks), and ``M``."""
    import numpy as np

    d_u, d_w = (np.asarray(a.downstream, float) for a in protocol.actions)
    b = (d_u - d_w) / np.linalg.norm(d_u - d_w)
    M = np.eye(3) - 2 * np.outer(b, b)
    W = protocol.actions[1]
    return (np.trace(W.rotation @ M) + 1) / 2, (np.trace(W.flipped @ M) + 1) / 2, M


def decide_candidate(cand: PlaneCandidate, max_period: int = 60, max_atoms: int = 4000) -> dict:
    """The exact verdict of one candidate (a dict, also stored in ``cand.result``).

    The search runs level by level with no area limit (a search that drops
    atoms cannot certify periodicity) until a verdict, ``max_period``, or a
    partition of more than ``max_atoms`` atoms (then undecided at that level:
    a periodic protocol's partition is its tiling, a few dozen atoms)."""
    from pwi_geom import CellSearch, periodicity

    t0 = time.monotonic()
    try:
        proto = cand.protocol()
        proto.field  # built here, so that a field over the degree limit is reported, not raised
    except ValueError as exc:  # the grammar's limits (length, sqrt count) or the field's degree
        cand.result = {"verdict": "not expressible", "reason": str(exc).splitlines()[0][:300]}
        return cand.result
    search = CellSearch(proto, max_period=max_period, min_area=0.0)
    v = None
    while search.level < max_period:
        v = periodicity(search, search.level + 1, stop=True, tiles=True)
        if v.verdict != "undecided" or len(search.partition.atoms) > max_atoms:
            break
    out = {"field_degree": proto.field.degree, **v.to_dict(tiles=True)}
    if v.verdict == "undecided" and len(search.partition.atoms) > max_atoms:
        out["stopped_by"] = f"more than {max_atoms} atoms at level {search.level}"
    out["seconds"] = round(time.monotonic() - t0, 3)
    cand.result = out
    return out


def catalogue_row(cand: PlaneCandidate, result: dict) -> dict:
    """One candidate and its verdict as a row of the catalogue's JSON."""
    return {"sense": cand.sense, "alpha": f"{cand.alpha}", "beta": f"{cand.beta}",
            "alpha_deg": float(180 * cand.alpha), "beta_deg": float(180 * cand.beta),
            "theta_z": cand.theta, "theta_x": cand.theta, "axis_angle": cand.axis_angle,
            "theta_deg": cand.theta_deg, "axis_angle_deg": cand.axis_angle_deg, **result}


def _cost_key(cand: PlaneCandidate):
    """Cheapest fields first (the lcm of the two denominators), so that a run
    stopped early has decided whole classes of denominators."""
    return (math.lcm(cand.alpha.denominator, cand.beta.denominator), cand.sense, cand.alpha, cand.beta)


def _settings(denominators, senses, max_period, max_atoms, alphas=None) -> dict:
    out = {"denominators": list(denominators), "senses": list(senses), "max_period": max_period,
           "max_atoms": max_atoms}
    if alphas is not None:
        out["alphas"] = [str(a) for a in alphas]
    return out


def _resumed(out, settings: dict) -> dict:
    """The decided rows of an earlier catalogue at ``out`` made with the same
    settings, by ``(sense, alpha, beta)``.  Rows the grammar or the degree limit
    refused (``"not expressible"``) are decided again: those limits belong to
    the code, not to the settings."""
    import json
    import os

    if out is None or not os.path.exists(out):
        return {}
    try:
        with open(out) as fh:
            old = json.load(fh)
        same = all(old[k] == settings[k] for k in settings) and old.get("alphas") == settings.get("alphas")
        rows = old["candidates"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"out: {out} exists and is not a catalogue of this program ({exc}); "
                         "move it away or choose another path") from None
    if not same:
        raise ValueError(f"out: {out} was made with other settings "
                         f"({ {k: old.get(k) for k in settings} }, asked {settings}); "
                         "move it away or choose another path")
    return {(r["sense"], r["alpha"], r["beta"]): r for r in rows if r.get("verdict") != "not expressible"}


def periodic_catalogue(denominators=DENOMINATORS, senses=SENSES, max_period: int = 60, max_atoms: int = 4000,
                       *, alphas=None, executor=None, workers: int | None = None, out=None,
                       progress: bool = False) -> dict:
    """Enumerate :func:`plane_candidates` and decide each
    (:func:`decide_candidate`): the catalogue as a JSON-friendly dict.

    Parameters
    ----------
    denominators, senses, alphas
        As for :func:`plane_candidates`.
    max_period, max_atoms
        As for :func:`decide_candidate`.
    executor : None, Executor or distributed.Client
        Where the candidates are decided (:func:`diffusion.as_executor`); the
        verdicts do not depend on it.  ``None``: ``workers`` local processes.
    workers : int, optional
        Local processes for ``executor=None`` (default 1: in this process).
    out : path, optional
        A JSON file rewritten (atomically) after every decided candidate, so an
        interrupted run keeps what it decided; if it already holds a catalogue
        of the same settings, its decided candidates are kept (the run resumes).
    progress : bool
        A progress bar of candidates.

    Candidates are decided cheapest field first; the rows are returned (and
    written) in the order of :func:`plane_candidates`, with ``done`` and
    ``n_candidates`` saying how far a partial file got, and
    ``candidate_seconds`` the decided candidates' own times summed (resumed
    ones included; not the wall time).
    """
    from diffusion import Runner

    from pwi_geom import atomic_write_text, check_output_path, dumps_json

    alphas = _alphas(alphas)
    cands = plane_candidates(denominators, senses, alphas)
    settings = _settings(denominators, senses, max_period, max_atoms, alphas)
    if out is not None:
        check_output_path(out, "out", suffixes=(".json",))
    rows = _resumed(out, settings)
    keys = [(c.sense, f"{c.alpha}", f"{c.beta}") for c in cands]

    def catalogue() -> dict:
        done = [rows[k] for k in keys if k in rows]
        counts = {}
        for r in done:
            counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        family = ("theta_z = theta_x; rotoreflection angles of g = W o M equal to pi*a/q with q in "
                  f"{list(denominators)}")
        if alphas is not None:
            family += f"; the smaller angle pi times one of {[str(a) for a in alphas]}"
        return {"family": family, **settings, "n_candidates": len(cands), "done": len(done),
                "counts": counts, "candidate_seconds": round(math.fsum(r.get("seconds", 0.0) for r in done), 1),
                "candidates": done}

    todo = sorted((i for i, k in enumerate(keys) if k not in rows), key=lambda i: _cost_key(cands[i]))
    with Runner(executor, workers if executor is not None else (workers or 1), max_tasks=max(1, len(todo)),
                progress=progress, total=len(todo), unit="protocol", desc="candidates") as run:

        def on_done(i, result):
            r = dict(result)
            if r.get("verdict") != "periodic":
                r.pop("tiles", None)
            rows[keys[i]] = catalogue_row(cands[i], r)
            if out is not None:
                atomic_write_text(out, dumps_json(catalogue(), indent=1) + "\n")
            run.advance(1)

        while todo or run.in_flight:
            while todo and not run.full:
                i = todo.pop(0)
                run.submit(i, decide_candidate, cands[i], max_period, max_atoms)
            run.wait(on_done)
    return catalogue()
