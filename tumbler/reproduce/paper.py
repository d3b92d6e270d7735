"""The paper's own numbers, against which ``tumbler reproduce`` checks the models.

Zaman, Yu, Park, Ottino, Lueptow, Umbanhowar, *Persistent structures in a
three-dimensional dynamical system with flowing and non-flowing regions*,
Nat. Commun. 9, 3122 (2018).  These are the parameters, experimental or
estimated values and sharp statements of the paper; the libraries
(``pwi_geom``, ``flowing_layer``, ``diffusion``) hold none of them.

>>> PAPER_ESTIMATE_5757
350.0
>>> sorted(PAPER_EXPERIMENTS)
['57,57 run 1', '57,57 run 2', '90,90']
>>> PAPER_EXPERIMENT_STATEMENTS[(57, 57, 2)]
'Fig. 1b (experiment): 326 iterations in A, 101 in B, 73 outside'
"""

__all__ = ["PAPER_ESTIMATE_5757", "PAPER_EXPERIMENTS", "PAPER_EXPERIMENT_STATEMENTS",
           "PAPER_PWI_ITERATIONS", "PAPER_FL_ITERATIONS", "PAPER_EPS", "PAPER_EPS_SERIES",
           "PAPER_RADIUS", "PAPER_VIDEO_ITERATIONS", "PAPER_VANISHING_EPS"]

PAPER_PWI_ITERATIONS = 10000
"""Iterations of the PWI pictures (the sampled exceptional set)."""

PAPER_FL_ITERATIONS = 500
"""Iterations of the FL Poincare sections and of each experiment."""

PAPER_EPS = 0.15
"""Layer thickness of the FL figures (Figs. 1c-4c, 6, the SI videos)."""

PAPER_EPS_SERIES = (0.0, 0.05, 0.10, 0.15, 0.20)
"""Layer thicknesses of Fig. 5 and Extended Data Fig. 1c."""

PAPER_RADIUS = 0.9
"""Radius of the shell on which the sections are seeded and shown."""

PAPER_VIDEO_ITERATIONS = 3
"""Iterations shown in each SI video."""

PAPER_ESTIMATE_5757 = 350.0
"""The paper's diffusive estimate of the mean residence time in the (57, 57) islands."""

PAPER_EXPERIMENTS = {
    "57,57 run 1": {"protocol": (57, 57), "iterations": 500, "in": {"A": 500, "B": 0}, "outside": 0},
    "57,57 run 2": {"protocol": (57, 57), "iterations": 500, "in": {"A": 326, "B": 101}, "outside": 73},
    "90,90": {"protocol": (90, 90), "iterations": 500, "in": {"A": 263, "B": 46},
              "mean_per_visit": {"A": 37.6, "B": 11.5}},
}
"""Experimental bookkeeping of the paper (Figs. 1b and 2a), 500 iterations each."""


def _statements():
    r1, r2, r3 = (PAPER_EXPERIMENTS[k] for k in ("57,57 run 1", "57,57 run 2", "90,90"))
    return {
        (57, 57, 1): f"Fig. 1a (experiment): {r1['in']['A']} of {r1['iterations']} iterations in A1-A3",
        (57, 57, 2): f"Fig. 1b (experiment): {r2['in']['A']} iterations in A, {r2['in']['B']} in B, "
                     f"{r2['outside']} outside",
        (90, 90, 1): f"Fig. 2a (experiment): {r3['in']['A']} iterations in A1-A2 "
                     f"({r3['mean_per_visit']['A']} per visit), {r3['in']['B']} in B1-B2 "
                     f"({r3['mean_per_visit']['B']} per visit)",
    }


PAPER_EXPERIMENT_STATEMENTS = _statements()
"""The experiments of Figs. 1a, 1b and 2a in words, keyed by ``(theta_z, theta_x, run)``."""

PAPER_VANISHING_EPS = {(57, 57): 0.20, (90, 90): None, (45, 45): 0.05}
"""Fig. 5: the ``eps`` by which every PWI cell of a protocol is gone (None: they persist
up to the largest ``eps`` of the series, 0.20)."""
