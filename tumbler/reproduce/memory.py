"""Peak memory of a reproduce run, estimated from its :class:`Settings` before computing.

The estimate is the interpreter with the compiled models (:data:`BASE`), plus
what the run keeps (the FL sections of every protocol and ``eps`` drawn, in
float32 as computed and float64 as drawn; the sampled PWI rasters), plus the
largest temporary need of one panel (the exact arcs of a PWI panel, the
copies of a section a panel makes, the frames of a video, the figure's
images).  It is meant as an upper bound; the slow test of the quick run
checks it against the measured peak.

>>> from tumbler.reproduce.settings import Settings
>>> est = estimate_memory(Settings.for_mode(True), ["fig2b"])
>>> 0.5e9 < est["total"] < 2e9
True
"""

from __future__ import annotations


from diffusion.resources import available_memory

__all__ = ["estimate_memory", "available_memory", "check_memory", "BASE"]

BASE = 600 * 2 ** 20
"""Interpreter, numpy, numba kernels, matplotlib and the island finder (measured: about 300 MB)."""

_ARC_BYTES = 4096       # one exact arc of the exceptional set (measured: about 3.5 kB)
_ARCS_PER_K2 = 3.5      # exact arcs of both colours after k iterations: about 3.5 k^2 (measured)


def _sections(settings, panels):
    """The (theta_z, theta_x, eps) of every FL section the panels draw."""
    need = set()
    for p in panels:
        tz, tx = p.protocol
        if p.kind in ("fl", "fl_half", "views", "video"):
            need.add((tz, tx, float(settings.eps)))
        elif p.kind == "series":
            need.update((tz, tx, float(e)) for e in settings.eps_series if e > 0)
    return need


def estimate_memory(settings, names) -> dict:
    """Estimated peak memory (bytes) of reproducing the panels ``names`` with
    ``settings``: ``{"total", "base", "kept", "temporary", "largest"}``
    (``largest``: the panel with the largest temporary need)."""
    from .eps_series import VIDEO_POINTS, VIEW_POINTS, video_frames
    from .registry import PANELS, resolve_names

    s = settings
    panels = [PANELS[n] for n in resolve_names(names)]
    n_sec = s.fl_iterations * s.fl_seeds * 2          # points of one section (both colours)
    sec64 = n_sec * 3 * 8
    sec_kept = 2 * (s.fl_iterations + 1) * s.fl_seeds * 3 * 4 + sec64
    kept = len(_sections(s, panels)) * sec_kept
    pwi_protocols = {p.protocol for p in panels if p.kind == "pwi"} | \
        ({p.protocol for p in panels if p.kind == "series"} if 0 in s.eps_series else set())
    kept += len(pwi_protocols) * 2 * s.raster ** 2
    figure = 2 * 4 * 8 * s.raster ** 2 * max(2, len(s.eps_series))   # RGBA float64 images, resampled
    temp = {"figure": figure}
    for p in panels:
        if p.kind == "pwi":
            t = _ARCS_PER_K2 * s.exact_arc_iterations ** 2 * _ARC_BYTES
        elif p.kind in ("fl", "fl_half"):
            t = 4 * sec64          # the half-iteration copies, the concatenation, its projection
        elif p.kind == "series":
            t = 3 * sec64
        elif p.kind == "views":
            n = min(n_sec, VIEW_POINTS[0] if s.quick else VIEW_POINTS[1])
            t = 2 * sec64 + 12 * n * 3 * 8
        elif p.kind == "video":
            from pwi_geom import Protocol

            n = min(n_sec, VIDEO_POINTS[0] if s.quick else VIDEO_POINTS[1])
            t = 2 * sec64 + (video_frames(s, Protocol(*p.protocol)) + 8) * n * 3 * 8
        elif p.kind == "residence":
            t = 16 * s.residence_tracers * s.residence_iterations + 64 * s.virtual_repeats * 500
        else:  # sim
            t = 64 * s.experiment_iterations * 3 * 8
        temp[p.name] = int(t) + figure
    largest = max(temp, key=temp.get)
    total = BASE + kept + temp[largest]
    return {"total": int(total), "base": BASE, "kept": int(kept), "temporary": int(temp[largest]),
            "largest": largest}


def _gb(x):
    return f"{x / 1e9:.1f} GB"


def check_memory(settings, names, available=None) -> dict:
    """Refuse (``ValueError``, one line with the estimate and the available
    memory) a run whose estimated peak does not fit; returns the estimate."""
    est = estimate_memory(settings, names)
    avail = available_memory() if available is None else available
    if avail is not None and est["total"] > avail:
        raise ValueError(f"this run needs about {_gb(est['total'])} of memory (kept sections and "
                         f"rasters {_gb(est['kept'])}, largest panel {est['largest']} "
                         f"{_gb(est['temporary'])}), but {_gb(avail)} is available; reduce the tracer "
                         "counts, iterations or raster of the settings, or draw fewer panels")
    return est
