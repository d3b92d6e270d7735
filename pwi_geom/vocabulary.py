"""The project's vocabulary: one name per quantity, in one machine-readable table.

:data:`VOCABULARY` lists each quantity with its name in the public API (the
parameters, attributes and JSON keys of every package), its unit and the
synonyms that are rejected (``tests/test_vocabulary.py`` reads the public
signatures with :mod:`inspect` and fails on any of them).  The
documentation's table (Geometry and conventions) is made from it.

Names renamed in 0.2 keep working for one release: :func:`renamed` maps a
deprecated keyword argument onto its new name with a
:class:`DeprecationWarning` that names the new one, and
:func:`deprecated_alias` does the same for an attribute.  A rename whose new
name is still the deprecated alias of another is made in two releases
(:data:`PENDING_RENAMES`): ``Track.n_iter`` (the count) keeps working without
a warning in 0.2 because ``Track.iterations`` is the deprecated alias of the
array ``Track.iteration`` until the next release.

Examples
--------
>>> @renamed(n="iterations")
... def run(points, iterations=1):
...     return iterations
>>> import warnings
>>> with warnings.catch_warnings(record=True) as w:
...     warnings.simplefilter("always")
...     run(None, n=3), str(w[0].message)
(3, "run(): the parameter 'n' is deprecated, use 'iterations' (renamed in tumbler 0.2)")
>>> run(None, n=3, iterations=3)
Traceback (most recent call last):
...
TypeError: run() got both 'n' (deprecated) and 'iterations'
"""

from __future__ import annotations

import functools
import warnings

__all__ = ["VOCABULARY", "RENAMES", "PENDING_RENAMES", "rejected_names", "renamed", "deprecated_alias"]

#: quantity -> name, unit, where it appears, rejected synonyms
VOCABULARY = [
    # one exception to "rejected": Track.n_iter (the count) in 0.2, not deprecated until Track.iterations
    # is free (PENDING_RENAMES; tests/test_vocabulary.py ALLOWED_ATTRIBUTES)
    {"quantity": "number of iterations of the map (or of one action)", "name": "iterations",
     "unit": "iterations", "rejected": ["n", "n_iter", "niter", "n_iterations", "steps"]},
    {"quantity": "iteration number (of a tracer's state, or of each row of a track)", "name": "iteration",
     "unit": "iterations", "rejected": []},
    {"quantity": "number of tracers (particles) of a study", "name": "tracers", "unit": "1",
     "rejected": ["n_tracers", "ntracers", "n_particles"]},
    {"quantity": "radius of the sub-shell (sphere) of a section or a study, a length", "name": "radius",
     "unit": "R (tumbler radius)", "rejected": ["shell", "r_shell", "shell_radius"]},
    {"quantity": "angular radius of a disc, cell or island (radians)", "name": "radius_rad", "unit": "rad",
     "rejected": ["angular_radius"]},
    {"quantity": "angular radius of a disc, cell or island (degrees)", "name": "radius_deg", "unit": "degree",
     "rejected": []},
    {"quantity": "area (solid angle) of a cell, island or region, a float", "name": "area_sr", "unit": "sr",
     "rejected": ["area_float"]},
    {"quantity": "certified area interval [lo, hi] of a cell", "name": "area_interval_sr", "unit": "sr",
     "rejected": ["area_interval", "area_sr_interval"]},
    {"quantity": "uncertainty of an island's area (sampling and resolution band)", "name": "area_error_sr",
     "unit": "sr", "rejected": ["area_error"]},
    {"quantity": "angular diameter of a region (the disc of the same area)", "name": "region_diameter_rad",
     "unit": "rad", "rejected": ["region_size"]},
    {"quantity": "flowing-layer thickness", "name": "eps", "unit": "R", "rejected": []},
    {"quantity": "distance to the free surface at which the backward pixel method counts a hit",
     "name": "surface_distance", "unit": "rad", "rejected": ["phi_eps"]},
    {"quantity": "the same for the atlas's Phi", "name": "phi_surface_distance", "unit": "rad", "rejected": []},
    {"quantity": "number of points along a sampled curve", "name": "points", "unit": "1", "rejected": []},
    {"quantity": "normal vector of a great circle (a cut)", "name": "normal", "unit": "1", "rejected": []},
    {"quantity": "sequence of pieces of the map visited by a point", "name": "itinerary", "unit": "",
     "rejected": []},
    {"quantity": "sequence of regions visited by a tracer", "name": "region_itinerary", "unit": "",
     "rejected": []},
]

#: every rename of 0.2: (where, old name, new name); CHANGELOG.md lists the same.  On the
#: command line (``where`` says "flag") the old flag stays a hidden alias that prints a note.
RENAMES = [
    ("pwi_geom: forward, forward_fast, inverse, exact_forward, exact_inverse, itinerary, plot_exceptional, "
     "Partition.iterate", "n", "iterations"),
    ("pwi_geom: exceptional_set, exceptional_points", "n_iter", "iterations"),
    ("pwi_geom: backward_coverage, backward_hits, sampled_coverage, BackwardSampler, converged_coverage",
     "eps", "surface_distance"),
    ("pwi_geom: SphericalPolygon.boundary_float, Cell.boundary_float, Arc.sample", "n", "points"),
    ("pwi_geom: SphericalPolygon.split, SphericalPolygon.intersect", "n", "normal"),
    ("pwi_geom: Cell (attribute)", "area_interval", "area_interval_sr"),
    ("pwi_geom: Cell (attribute)", "area_float", "area_sr"),
    ("pwi_geom: SphericalPolygon (method area_float() -> property)", "area_float", "area_sr"),
    ("pwi_geom: JSON of a cell", "area_sr_interval", "area_interval_sr"),
    ("flowing_layer: fl_map, fl_inverse, reference_map, jacobian, jacobian_det, FlowModel.run, .map, "
     ".inverse, .orbit", "n", "iterations"),
    ("flowing_layer: Island (attribute)", "radius", "radius_rad"),
    ("flowing_layer: Island (attribute)", "area", "area_sr"),
    ("diffusion: run_study, virtual_experiment, seed_positions, read_track, RegionSet.describe, "
     "SojournStats.summary", "shell", "radius"),
    ("diffusion: run_study, scaling_study, virtual_experiment, estimate_resources, StochasticModel.advance, "
     ".advance_observed, SojournRecorder, SojournStats", "n_iter", "iterations"),
    ("diffusion: run_study, scaling_study, estimate_resources, SojournRecorder", "n_tracers", "tracers"),
    ("diffusion: seed_positions", "n", "tracers"),
    ("diffusion: DiscRegion (parameter and attribute)", "angular_radius", "radius_rad"),
    ("diffusion: function", "region_size", "region_diameter_rad"),
    ("diffusion.plotting: function", "itinerary", "region_itinerary"),
    ("tumbler.atlas: atlas", "phi_eps", "phi_surface_distance"),
    ("diffusion: SojournStats (field), SojournRecorder (attribute)", "n_iter", "iterations"),
    ("diffusion: SojournStats (property)", "n_tracers", "tracers"),
    ("pwi_geom: Atom (property)", "n_iterations", "iterations"),
    ("pwi_geom: Cell (attribute)", "radius_float", "radius_rad"),
    ("pwi_geom: Cell.to_sympy keys", "radius, area", "radius_rad, area_sr"),
    ("pwi_geom: the dict of exceptional_set and exceptional_points", "n_iter", "iterations"),
    ("flowing_layer: TubeSection (property)", "area", "area_sr"),
    ("diffusion: DiscRegion (property)", "area", "area_sr"),
    ("pwi_geom: function (check_points_in(points, 'hemisphere'))", "validate_points", "check_points_in"),
    ("flowing_layer: function (pwi_geom.check_points_in(points, 'half_ball'), the array only, not "
     "(array, was_1d))", "check_points", "check_points_in"),
    ("flowing_layer: Island (attribute)", "area_error", "area_error_sr"),
    ("diffusion: Track (field, and the constructor's keyword: the iteration number of each row, as the CSV "
     "column; Track.iterations stays the array in 0.2, a deprecated alias, and becomes the count in the next "
     "release, see PENDING_RENAMES)", "iterations", "iteration"),
    ("diffusion: the keys of a checkpoint's manifest and of StudyResult.to_dict (tumbler residence --json); "
     "a checkpoint written under the old keys resumes", "n_tracers, n_iter, shell", "tracers, iterations, radius"),
    ("tumbler track --json (key)", "n_iter", "iterations"),
    ("tumbler.atlas: the JSON of a protocol (tumbler atlas --json)", "cells_area_sr", "cells_area_interval_sr"),
    ("tumbler.atlas: the JSON's phi_settings (the store's attribute keeps eps, atlas format 2)", "eps",
     "surface_distance"),
    ("tumbler.reproduce: the numbers of a PWI panel (results of 0.1 still read)", "area_sr_interval_each",
     "area_interval_sr_each"),
    # the command line: a flag is the library's parameter with dashes (the old flag a hidden alias with a note)
    ("tumbler section, islands, residence, track (flag)", "--shell", "--radius"),
    ("tumbler coverage (flag; --eps is the layer thickness everywhere else)", "--eps", "--surface-distance"),
    ("tumbler atlas (flag)", "--phi-eps", "--phi-surface-distance"),
]

#: renames announced for the next release, not made in 0.2: the new name is still the deprecated alias
#: of another rename of 0.2, so the old name keeps working without a warning in 0.2 (the first step)
#: and becomes a deprecated alias of the new one in the next release (the second step).  CHANGELOG.md
#: lists the same.
PENDING_RENAMES = [
    ("diffusion: Track (property: the number of iterations the track spans, rows - 1; in 0.2 "
     "Track.iterations is the deprecated alias of the array Track.iteration)", "n_iter", "iterations"),
]


def rejected_names() -> dict[str, str]:
    """Every rejected synonym -> the name to use instead.

    >>> rejected_names()["n_iter"]
    'iterations'
    """
    return {r: row["name"] for row in VOCABULARY for r in row["rejected"]}


def renamed(**old_to_new):
    """Decorator: accept each deprecated keyword ``old`` as ``new`` with a
    :class:`DeprecationWarning` (one release).  The signature shown by
    :func:`inspect.signature` is the new one."""
    def deco(f):
        @functools.wraps(f)
        def wrapper(*args, **kwargs):
            for old, new in old_to_new.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{f.__name__}() got both {old!r} (deprecated) and {new!r}")
                    warnings.warn(f"{f.__name__}(): the parameter {old!r} is deprecated, use {new!r} "
                                  "(renamed in tumbler 0.2)", DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            return f(*args, **kwargs)

        wrapper.__renamed__ = dict(old_to_new)
        return wrapper
    return deco


def deprecated_alias(new: str, old: str):
    """A read-only property ``old`` returning attribute ``new`` with a
    :class:`DeprecationWarning` (one release)."""
    def get(self):
        warnings.warn(f"{type(self).__name__}.{old} is deprecated, use {new!r} (renamed in tumbler 0.2)",
                      DeprecationWarning, stacklevel=2)
        return getattr(self, new)

    prop = property(get, doc=f"Deprecated alias of :attr:`{new}` (renamed in tumbler 0.2).")
    prop.fget.__deprecated_alias__ = new
    return prop
