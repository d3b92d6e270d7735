"""Collisional diffusion and Monte Carlo residence-time studies.

The deterministic tumbler models -- ``pwi_geom`` (eps = 0) and
``flowing_layer`` (eps > 0) -- plus one Gaussian kick of rms ``d`` per pass
through the flowing layer (:class:`StochasticModel`), island membership
(:class:`RegionSet`), sojourn bookkeeping (:mod:`diffusion.sojourns`),
ensembles and sweeps through any executor with checkpoints
(:func:`run_study`, :func:`scaling_study`, :func:`virtual_experiment`) and
experimental tracks (:func:`read_track`).

Examples
--------
>>> from pwi_geom import Protocol
>>> from diffusion import run_study, SequentialExecutor
>>> res = run_study(Protocol(57, 57), eps=0.0, n_tracers=30, n_iter=50, seed=1,
...                 executor=SequentialExecutor(), progress=False)
>>> [d["name"] for d in res.summary()]
['A', 'B']
"""

from .checkpoint import Checkpoint
from .executor import SequentialExecutor, as_executor, default_workers
from .langevin import (DEFAULT_DIAMETER, StochasticModel, TracerState, diffusivity_from_rms,
                       rms_from_diffusivity)
from .membership import DiscRegion, RegionSet, region_size
from .sojourns import SojournRecorder, SojournStats, mean_residence, sojourns_from_labels
from .study import (PAPER_ESTIMATE_5757, PAPER_EXPERIMENTS, StudyResult, default_regions,
                    fit_power_law, run_study, scaling_study, seed_positions, virtual_experiment)

__all__ = [
    "DEFAULT_DIAMETER", "StochasticModel", "TracerState", "rms_from_diffusivity",
    "diffusivity_from_rms",
    "DiscRegion", "RegionSet", "region_size",
    "SojournRecorder", "SojournStats", "mean_residence", "sojourns_from_labels",
    "run_study", "StudyResult", "default_regions", "seed_positions", "scaling_study",
    "fit_power_law", "virtual_experiment", "PAPER_EXPERIMENTS", "PAPER_ESTIMATE_5757",
    "as_executor", "SequentialExecutor", "default_workers", "Checkpoint",
]
