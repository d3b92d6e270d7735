"""A protocol atlas: exact cells and mixing over a grid of protocols.

:func:`atlas` evaluates every protocol of a grid ``theta_z x theta_x x
axis_angle`` -- the exact cells (complete to a period and an area, as
``tumbler cells``), the certified mixing bound, certified periodicity,
optionally the sampled coverage Phi of the backward pixel method and the
flowing-layer islands -- and returns an :class:`xarray.Dataset`.  The
symmetries of protocol space (see :mod:`tumbler.atlas.core`: three mirrors
and the exchange ``theta_z <-> theta_x``) let it compute the cells on a
fundamental domain only and fill the rest; the variable ``computed`` says
which points were computed (``phi_computed`` for Phi and
``converged_computed`` for the converged coverage of ``tolerance=``, which
use the mirrors only; the flowing-layer islands are computed at every
point).  The table :data:`ATLAS_VARIABLES` says, per variable, its group of
symmetries, how it is read from a protocol's summary and written to JSON.  With ``store=`` the dataset is written to a zarr
store block by block as it is computed, and a rerun continues an interrupted
run.

Examples
--------
>>> ds = atlas([60, 90, 120], [90], max_period=3, min_area=1e-3, progress=False)
>>> ds.sizes["theta_z"], bool(ds.periodic.sel(theta_z=90, theta_x=90, axis_angle=90))
(3, True)
>>> ds.computed.values.ravel().tolist()  # 120 is the mirror image of 60
[True, True, False]
"""

from .atlas import ATLAS_VARIABLES, INT_RANGES, MAX_POINTS, atlas, atlas_json, grid_values
from .core import certified_periodic, orbit_keys, protocol_summary
from .plotting import figure_atlas
from .store import STORE_FORMAT, AtlasStoreWarning

__all__ = ["atlas", "atlas_json", "grid_values", "ATLAS_VARIABLES", "INT_RANGES", "MAX_POINTS", "protocol_summary", "certified_periodic",
           "orbit_keys", "figure_atlas", "STORE_FORMAT", "AtlasStoreWarning"]
