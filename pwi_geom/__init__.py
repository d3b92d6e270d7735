"""Exact piecewise-isometry (eps = 0) model of the biaxial spherical tumbler.

Atoms are convex spherical polygons bounded by great-circle arcs, cut and
shuffled exactly over the real number field of the protocol's angles (the
real cyclotomic field for rational degrees).
"""

from .angles import AlgebraicAngle, format_degrees, parse_degrees
from .field import FieldElement, NumberField, RealCyclotomicField, field_for_angles
from .predicates import LazyVec, orient, predicate_stats, reset_predicate_stats, side
from .protocol import Action, PackedActions, Protocol, check_protocol
from .polygon import SphericalPolygon, lower_hemisphere
from .partition import Atom, ExactRotations, Partition
from .region import Region, cap_area_sr, cap_radius_deg
from .cells import Cell, CellSearch, coverage_upper, find_cells
from .exceptional import Arc, cut_arcs, exceptional_points, exceptional_set, push_arcs
from .plotting import figure_cells, figure_exceptional, plot_cells, plot_exceptional, project
from .io import (FIGURE_SUFFIXES, atomic_write, atomic_write_bytes, atomic_write_text, check_output_path,
                 check_output_paths, dumps_json, json_value, save_figure, write_json)
from .numba_cache import njit_variant
from .vocabulary import PENDING_RENAMES, RENAMES, VOCABULARY, deprecated_alias, rejected_names, renamed
from .validation import check_flag, check_int, check_min_area, check_points_in, check_real
from .backward_coverage import BackwardSampler, backward_coverage, backward_hits, inside_cells, lambert_pixels, sampled_coverage
from .periodic import Periodicity, Tile, certified_periodic, periodicity, root_of_unity_order
from .converged import converged_cost, converged_coverage
from .pwi_map import (action_inverse, action_map, exact_forward, exact_half_map, exact_inverse,
                      forward, forward_fast, half_map, inverse, itinerary, validate_points)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    # angles and protocol
    "parse_degrees", "format_degrees", "AlgebraicAngle", "Protocol", "Action", "PackedActions", "check_protocol",
    # exact arithmetic and predicates
    "NumberField", "RealCyclotomicField", "FieldElement", "field_for_angles",
    "LazyVec", "orient", "side", "predicate_stats", "reset_predicate_stats",
    # the map
    "forward", "forward_fast", "inverse", "half_map", "action_map", "action_inverse",
    "exact_forward", "exact_inverse", "exact_half_map", "itinerary",
    "validate_points",  # deprecated (0.2): check_points_in
    # geometry, partition, cells
    "SphericalPolygon", "lower_hemisphere", "Atom", "ExactRotations", "Partition",
    "Cell", "CellSearch", "find_cells", "coverage_upper",
    # the region interface (cells, islands, discs)
    "Region", "cap_radius_deg", "cap_area_sr",
    # exceptional set and figures
    "Arc", "cut_arcs", "exceptional_set", "exceptional_points", "push_arcs",
    "project", "plot_cells", "plot_exceptional", "figure_cells", "figure_exceptional",
    # result files (shared by every package of the project)
    "atomic_write", "atomic_write_bytes", "atomic_write_text", "json_value", "dumps_json", "write_json",
    "save_figure", "check_output_path", "check_output_paths", "FIGURE_SUFFIXES",
    # argument checks (shared by every package of the project)
    "check_int", "check_real", "check_flag", "check_min_area", "check_points_in",
    # compiled kernels
    "njit_variant",
    # the vocabulary (one name per quantity) and the deprecated aliases of renamed names
    "VOCABULARY", "RENAMES", "PENDING_RENAMES", "rejected_names", "renamed", "deprecated_alias",
    # sampled coverage of the backward pixel method
    "backward_coverage", "backward_hits", "lambert_pixels", "BackwardSampler",
    # the sampled coverage outside the certified cells, and both sides pinned together
    "sampled_coverage", "inside_cells", "certified_periodic", "converged_coverage", "converged_cost",
    # the periodicity verdict (certified periodic, certified non-periodic, undecided)
    "periodicity", "Periodicity", "Tile", "root_of_unity_order",
]
