"""The parameters of one ``tumbler reproduce`` run (:class:`Settings`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from pwi_geom import check_int

from .paper import (PAPER_EPS, PAPER_EPS_SERIES, PAPER_FL_ITERATIONS, PAPER_PWI_ITERATIONS,
                    PAPER_RADIUS, PAPER_VIDEO_ITERATIONS)

__all__ = ["Settings"]


@dataclass(frozen=True)
class Settings:
    """Parameters of one reproduce run.

    The full run uses the paper's parameters where the paper states them
    (10,000 PWI iterations, 500 FL iterations, eps = 0.15, the eps series
    0..0.20, r = 0.9, 500-iteration experiments); tracer counts, which the
    paper does not state, are chosen so that the pictures are dense.
    ``quick`` divides the counts so the whole run takes a few minutes.

    >>> Settings.for_mode(True).fl_iterations, Settings.for_mode(False).fl_iterations
    (150, 500)
    """

    quick: bool = False
    pwi_seeds: int = 2000          #: seeds per cut for the sampled exceptional set
    pwi_iterations: int = PAPER_PWI_ITERATIONS
    raster: int = 900              #: pixels per side of the sampled exceptional-set image
    exact_arc_iterations: int = 200  #: exact arcs f^k(cut), k <= this (their number grows ~ k^2)
    max_period: int = 30           #: exact cell search: periods 1..max_period
    min_area: float = 1e-5         #: exact cell search: complete above this area (sr)
    fl_seeds: int = 2000           #: FL tracers per colour
    fl_iterations: int = PAPER_FL_ITERATIONS
    eps: float = PAPER_EPS
    eps_series: tuple = PAPER_EPS_SERIES
    radius: float = PAPER_RADIUS   #: seeds on the r = 0.9 shell
    island_max_period: int = 4     #: FL islands: periods searched
    island_grid: int = 6000        #: FL islands: scan points
    residence_tracers: int = 2000  #: residence study: tracers per protocol
    residence_iterations: int = 5000
    virtual_repeats: int = 500     #: repeats of each of the paper's experiments
    experiment_iterations: int = PAPER_FL_ITERATIONS
    experiment_runs: int = 2
    video_frames_per_action: int = 12
    video_iterations: int = PAPER_VIDEO_ITERATIONS
    seed: int = 20180101

    def __post_init__(self):
        ints = {"pwi_seeds": 1, "pwi_iterations": 0, "raster": 8, "exact_arc_iterations": 0,
                "max_period": 1, "fl_seeds": 1, "fl_iterations": 1, "island_max_period": 1,
                "island_grid": 1, "residence_tracers": 1, "residence_iterations": 1,
                "virtual_repeats": 1, "experiment_iterations": 1, "experiment_runs": 1,
                "video_frames_per_action": 1, "video_iterations": 1, "seed": 0}
        for name, lo in ints.items():
            v = getattr(self, name)
            check_int(v, f"Settings.{name}", lo)

        def number(name, v, ok, rng):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f"Settings.{name} must be a number in {rng}, got {v!r}")
            if not (math.isfinite(v) and ok(v)):
                raise ValueError(f"Settings.{name} must be a number in {rng}, got {v!r}")

        number("min_area", self.min_area, lambda v: 0 < v < 2 * math.pi, "(0, 2 pi)")
        number("eps", self.eps, lambda v: 0 < v < 0.5, "(0, 0.5)")
        number("radius", self.radius, lambda v: 0 < v <= 1, "(0, 1]")
        if not isinstance(self.eps_series, (tuple, list)) or not self.eps_series:
            raise TypeError(f"Settings.eps_series must be a non-empty tuple of numbers in [0, 0.5), "
                            f"got {self.eps_series!r}")
        for e in self.eps_series:
            number("eps_series", e, lambda v: 0 <= v < 0.5, "[0, 0.5)")
        object.__setattr__(self, "eps_series", tuple(float(e) for e in self.eps_series))

    @classmethod
    def for_mode(cls, quick: bool) -> "Settings":
        if not quick:
            return cls(quick=False)
        return cls(quick=True, pwi_seeds=300, pwi_iterations=1000, raster=600, exact_arc_iterations=40, max_period=16,
                   min_area=1e-4, fl_seeds=200, fl_iterations=150, video_frames_per_action=6,
                   island_grid=3000, residence_tracers=300, residence_iterations=1500,
                   virtual_repeats=100)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["eps_series"] = list(self.eps_series)
        return d
