"""The paper's own numbers, against which ``tumbler reproduce`` checks the models.

Zaman, Yu, Park, Ottino, Lueptow, Umbanhowar, *Persistent structures in a
three-dimensional dynamical system with flowing and non-flowing regions*,
Nat. Commun. 9, 3122 (2018).  These are experimental or estimated values
stated in the paper; the libraries (``pwi_geom``, ``flowing_layer``,
``diffusion``) hold none of them.

>>> PAPER_ESTIMATE_5757
350.0
>>> sorted(PAPER_EXPERIMENTS)
['57,57 run 1', '57,57 run 2', '90,90']
"""

__all__ = ["PAPER_ESTIMATE_5757", "PAPER_EXPERIMENTS"]

PAPER_ESTIMATE_5757 = 350.0
"""The paper's diffusive estimate of the mean residence time in the (57, 57) islands."""

PAPER_EXPERIMENTS = {
    "57,57 run 1": {"protocol": (57, 57), "n_iter": 500, "in": {"A": 500, "B": 0}, "outside": 0},
    "57,57 run 2": {"protocol": (57, 57), "n_iter": 500, "in": {"A": 326, "B": 101}, "outside": 73},
    "90,90": {"protocol": (90, 90), "n_iter": 500, "in": {"A": 263, "B": 46},
              "mean_per_visit": {"A": 37.6, "B": 11.5}},
}
"""Experimental bookkeeping of the paper (Figs. 1b and 2a), 500 iterations each."""
