"""Collisional diffusion and Monte Carlo residence-time studies.

The deterministic tumbler models -- ``pwi_geom`` (eps = 0) and
``flowing_layer`` (eps > 0) -- plus one Gaussian kick of rms ``d`` per pass
through the flowing layer (:class:`StochasticModel`), island membership
(:class:`RegionSet`), sojourn bookkeeping (:mod:`diffusion.sojourns`),
ensembles and sweeps through any executor with checkpoints
(:func:`run_study`, :func:`scaling_study`, :func:`virtual_experiment`) and
experimental tracks (:func:`read_track`).

The names below are imported lazily (on first use), so that worker processes
can pin their thread counts before numpy and numba load.

Examples
--------
>>> from pwi_geom import Protocol
>>> from diffusion import run_study, SequentialExecutor
>>> res = run_study(Protocol(57, 57), eps=0.0, tracers=30, iterations=50, seed=1,
...                 executor=SequentialExecutor(), progress=False)
>>> [d["name"] for d in res.summary()]
['A', 'B']
"""

from importlib import import_module as _import_module

_EXPORTS = {
    "checkpoint": ["Checkpoint"],
    "resources": ["usable_cpus", "available_memory", "check_memory", "check_time", "format_bytes",
                  "format_seconds", "MAX_SECONDS"],
    "executor": ["Runner", "SequentialExecutor", "as_executor", "check_workers", "connect", "connect_timeout",
                 "default_workers", "die_with_parent", "executor_slots", "process_pool"],
    "langevin": ["DEFAULT_DIAMETER", "StochasticModel", "TracerState", "diffusivity_from_rms",
                 "rms_from_diffusivity"],
    "membership": ["DiscRegion", "RegionSet", "region_diameter_rad", "region_size"],
    "sojourns": ["SojournRecorder", "SojournStats", "mean_residence", "sojourns_from_labels"],
    "study": ["StudyResult", "default_regions",
              "fit_power_law", "run_study", "estimate_resources", "check_resources",
              "SECONDS_PER_TRACER_ITERATION", "scaling_study", "seed_positions", "virtual_experiment"],
    "tracks": ["Track", "read_track", "classify_track", "track_statistics", "comparison_table"],
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'diffusion' has no attribute {name!r}")
    value = getattr(_import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(__all__) | {n for n in globals() if n.startswith("__")})
