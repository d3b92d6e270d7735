"""Flowing-layer (finite eps) model of the biaxial spherical tumbler.

The same :class:`pwi_geom.Protocol` drives this model and the PWI.  Main entry points:

* the map: :func:`flow` (one action for any time, closed form), :func:`fl_map`,
  :func:`fl_half_map`, :func:`fl_inverse`, :func:`in_layer`, and the paper's
  fixed-step integrator :func:`reference_flow` / :func:`reference_map`;
* the precompiled model of one (protocol, eps, interface): :func:`flow_model`
  (:class:`FlowModel`), and the interface-to-thickness rule
  :func:`layer_coefficients`;
* Poincare sections: :func:`poincare_section`, :func:`save_section`, :func:`load_section`;
* islands: periodic orbits :func:`periodic_orbit` (:mod:`flowing_layer.periodic_orbits`),
  island boundaries and areas :func:`island_boundary` (:mod:`flowing_layer.boundaries`),
  islands :func:`find_islands`, :class:`Island` (:mod:`flowing_layer.islands`), eps
  continuation :func:`continue_islands` (:mod:`flowing_layer.continuation`), islands
  through the ball :func:`island_tube` (:mod:`flowing_layer.island_tube`), mixing
  barriers :func:`barrier_orbit`, :func:`find_barrier` (:mod:`flowing_layer.barriers`);
* figures: :mod:`flowing_layer.plotting`.

Examples
--------
>>> import numpy as np
>>> from pwi_geom import Protocol
>>> import flowing_layer as fl
>>> p = Protocol(57, 57)
>>> x = np.array([[0.3, -0.8, 0.1]])
>>> y = fl.fl_map(x, p, 0.15, 10)
>>> bool(np.allclose(fl.fl_inverse(y, p, 0.15, 10), x, atol=1e-9))
True
"""

from .flow import (PAPER_DT, fl_half_map, fl_inverse, fl_map, flow, in_layer, jacobian, jacobian_det,
                   layer_thickness, layer_transit_time, reference_flow, reference_map)
from .barriers import barrier_orbit, find_barrier
from .boundaries import island_boundary
from .continuation import continue_islands
from .islands import Island, find_islands
from .periodic_orbits import periodic_orbit
from .island_tube import IslandTube, island_tube
from .model import FlowModel, LayerCoefficients, flow_model, layer_coefficients
from .validation import EPS_MAX, INTERFACES, check_eps, check_interface, check_points, check_protocol
from .section import Section, load_section, poincare_section, save_section, section_seeds

__all__ = [
    # the map
    "flow", "in_layer", "fl_map", "fl_half_map", "fl_inverse", "reference_flow", "reference_map",
    "layer_thickness", "layer_transit_time", "jacobian", "jacobian_det", "PAPER_DT",
    # the precompiled model of one (protocol, eps, interface); the interface-to-thickness rule
    "FlowModel", "flow_model", "LayerCoefficients", "layer_coefficients",
    # Poincare sections
    "Section", "section_seeds", "poincare_section", "save_section", "load_section",
    # islands
    "Island", "find_islands", "periodic_orbit", "island_boundary", "continue_islands",
    "barrier_orbit", "find_barrier", "IslandTube", "island_tube",
    # input checks (shared with the packages built on this one)
    "INTERFACES", "EPS_MAX", "check_eps", "check_interface", "check_protocol",
    "check_points",  # deprecated (0.2): pwi_geom.check_points_in(points, "half_ball")
]
