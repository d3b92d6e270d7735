"""Every panel of the paper the models compute (:data:`PANELS`), its groups and names."""

from __future__ import annotations

import string

from .common import Panel
from .diffusion_panels import residence_panel, sim_panel
from .eps_series import eps_series_panel, video_panel, views_panel
from .fl_panels import fl_panel
from .pwi_panels import pwi_panel

__all__ = ["PANELS", "GROUPS", "accepted_names", "resolve_names"]

_SIM = "simulated itinerary (virtual experiment of the diffusion package) replacing the experiment"


def _build_panels() -> dict[str, Panel]:
    P: list[Panel] = []
    # Fig. 1 (57, 57)
    P += [sim_panel("fig1a", 57, 57, 1, "Fig. 1a: " + _SIM),
          sim_panel("fig1b", 57, 57, 2, "Fig. 1b: " + _SIM),
          fl_panel("fig1c", 57, 57, "Fig. 1c: FL section, eps = 0.15"),
          pwi_panel("fig1d", 57, 57, "Fig. 1d: PWI exceptional set with its cells")]
    # Fig. 2 (90, 90)
    P += [sim_panel("fig2a", 90, 90, 1, "Fig. 2a: " + _SIM),
          fl_panel("fig2b", 90, 90, "Fig. 2b: FL section, eps = 0.15"),
          pwi_panel("fig2c", 90, 90, "Fig. 2c: PWI: period-2 rearrangement of the whole domain"),
          fl_panel("fig2d", 90, 90, "Fig. 2d: FL section after 500 + 1/2 iterations (A/B swap)", half=True)]
    # Fig. 3 (75, 60)
    P += [sim_panel("fig3a", 75, 60, 1, "Fig. 3a: " + _SIM),
          fl_panel("fig3b", 75, 60, "Fig. 3b: FL section, eps = 0.15"),
          pwi_panel("fig3c", 75, 60, "Fig. 3c: PWI: mostly mixed, a few small cells")]
    # Fig. 4 (45, 45)
    P += [sim_panel("fig4a", 45, 45, 1, "Fig. 4a: " + _SIM),
          sim_panel("fig4b", 45, 45, 2, "Fig. 4b: " + _SIM),
          fl_panel("fig4c", 45, 45, "Fig. 4c: FL section, eps = 0.15, with the mixing-barrier orbit"),
          pwi_panel("fig4d", 45, 45, "Fig. 4d: PWI: arrowhead pattern of small cells")]
    # Fig. 5: eps series
    for letter, proto in zip("abc", ((57, 57), (90, 90), (45, 45))):
        P.append(eps_series_panel(f"fig5{letter}", proto[0], proto[1],
                                  f"Fig. 5{letter}: eps series 0 .. 0.20"))
    # Fig. 6: bed and layer views
    for letter, proto, view in (("a", (57, 57), "bed"), ("b", (57, 57), "flowing layer"),
                                ("c", (45, 45), "bed"), ("d", (45, 45), "flowing layer")):
        P.append(views_panel(f"fig6{letter}", proto[0], proto[1],
                             "layer" if view == "flowing layer" else "bed",
                             f"Fig. 6{letter}: bottom view of the {view}, eps = 0.15"))
    # Extended Data Fig. 1 (45, 15)
    P += [sim_panel("ed1a", 45, 15, 1, "ED Fig. 1a: " + _SIM),
          sim_panel("ed1b", 45, 15, 2, "ED Fig. 1b: " + _SIM),
          eps_series_panel("ed1c", 45, 15, "ED Fig. 1c: FL sections with growing eps")]
    P += [residence_panel("residence", "Residence times (p. 4 and Figs. 1a-b, 2a): simulated "
                                       "ensembles and the experiments repeated")]
    # SI videos
    P += [video_panel("video1", 45, 45, "SI video 1: three iterations, bed and layer views, eps = 0.15"),
          video_panel("video2", 57, 57, "SI video 2: three iterations, bed and layer views, eps = 0.15")]
    return {p.name: p for p in P}


PANELS: dict[str, Panel] = _build_panels()
"""Panels by name, in paper order."""


def _groups() -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {"all": list(PANELS)}
    for n in PANELS:
        g = n.rstrip(string.ascii_lowercase) if not n.startswith("video") else None
        if n.startswith("ed1"):
            g = "ed1"
        if g and g != n:
            groups.setdefault(g, []).append(n)
    groups["videos"] = ["video1", "video2"]
    return groups


GROUPS: dict[str, list[str]] = _groups()
"""Groups of panels: ``fig1`` .. ``fig6``, ``ed1``, ``videos``, ``all``."""


def accepted_names() -> list[str]:
    """Every panel and group name, sorted."""
    return sorted(set(GROUPS) | set(PANELS))


def resolve_names(names) -> list[str]:
    """Expand figure names and groups (``fig1``, ``all``, ``videos``) into
    panel names in paper order; raises ``ValueError`` for an unknown name.

    >>> resolve_names(["fig2"])
    ['fig2a', 'fig2b', 'fig2c', 'fig2d']
    """
    if names is None or len(names) == 0:
        return list(PANELS)
    wanted: set[str] = set()
    for n in names:
        if not isinstance(n, str):
            raise ValueError(f"figure names must be strings, got {n!r}")
        key = n.strip().lower()
        if key in PANELS:
            wanted.add(key)
        elif key in GROUPS:
            wanted.update(GROUPS[key])
        else:
            raise ValueError(f"unknown figure {n!r}; accepted names: {', '.join(accepted_names())}")
    return [n for n in PANELS if n in wanted]
