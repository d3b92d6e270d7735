"""Regenerate the paper's figures from the models: the ``tumbler reproduce`` job.

Every panel of the paper (Zaman et al., Nat. Commun. 9, 3122 (2018)) that a
model of this project computes is one entry of :data:`PANELS`; each draws one
PNG (or GIF for the SI videos) and returns the numbers behind it together
with the paper's statements those numbers can be checked against.

Modules, one per concept: :mod:`~tumbler.reproduce.settings` (the run's
parameters), :mod:`~tumbler.reproduce.paper` (the paper's numbers),
:mod:`~tumbler.reproduce.common` (panels and the shared computations),
:mod:`~tumbler.reproduce.drawing`, :mod:`~tumbler.reproduce.orbits` and
:mod:`~tumbler.reproduce.sampling` (pictures, orbit letters, the sampled
indicator), the figure groups :mod:`~tumbler.reproduce.pwi_panels`,
:mod:`~tumbler.reproduce.fl_panels`, :mod:`~tumbler.reproduce.eps_series`
and :mod:`~tumbler.reproduce.diffusion_panels`,
:mod:`~tumbler.reproduce.claims`, :mod:`~tumbler.reproduce.summary`,
:mod:`~tumbler.reproduce.memory` (the peak-memory estimate) and
:mod:`~tumbler.reproduce.job` (:func:`reproduce`).

Conventions of the pictures (the paper's): bottom views, i.e. the lower
hemisphere seen from below, which is the ``(x, z)`` plane with ``x`` to the
right and ``z`` up; "blue" tracers are seeded on the U cut (PWI) or on the
flowing-layer boundary (FL) before the first rotation, "red" ones after the
first half iteration (each figure says so in its colour key).  Cell labels
follow the map: ``A2 = f(A1)``, ``A3 = f(A2)``; orbits are lettered by
decreasing cell area.

Examples
--------
>>> from tumbler.reproduce import resolve_names
>>> resolve_names(["fig2"])
['fig2a', 'fig2b', 'fig2c', 'fig2d']
>>> resolve_names(["fig9"])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: unknown figure 'fig9'; accepted names: all, ed1, ..., fig1d, ..., videos
"""

from __future__ import annotations

from .common import Context, Panel
from .drawing import bottom_view
from .job import reproduce
from .memory import available_memory, check_memory, estimate_memory
from .orbits import order_orbits
from .registry import GROUPS, PANELS, accepted_names, resolve_names
from .sampling import indicator_raster, sampled_exceptional_set
from .settings import Settings

__all__ = ["Settings", "Panel", "Context", "PANELS", "GROUPS", "resolve_names", "accepted_names",
           "reproduce", "bottom_view", "order_orbits", "sampled_exceptional_set", "indicator_raster",
           "estimate_memory", "check_memory", "available_memory"]
