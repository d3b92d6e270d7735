"""Flowing-layer (finite eps) model of the biaxial spherical tumbler."""

from .flow import (PAPER_DT, fl_half_map, fl_inverse, fl_map, flow, in_layer, jacobian, jacobian_det,
                   layer_thickness, layer_transit_time, reference_flow, reference_map)

__all__ = ["flow", "in_layer", "fl_map", "fl_half_map", "fl_inverse", "reference_flow", "reference_map",
           "layer_thickness", "layer_transit_time", "jacobian", "jacobian_det", "PAPER_DT"]
