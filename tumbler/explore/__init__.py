"""``tumbler explore``: protocol space in the browser, exact answers on a click.

A local web app (Bokeh server, every asset served from the installed
packages) over atlas stores: the map of a store on the left, the exact cells
of the picked or typed protocol on the right, computed by the project's own
functions in one worker process per server.  Needs the ``explore`` extra
(``pip install "tumbler[explore]"``: bokeh and platformdirs); this package
imports without it.

One module per concept:

* :mod:`~tumbler.explore.store`: the stores, the shipped atlas, the cache folder;
* :mod:`~tumbler.explore.inputs`: what the page may send, checked as the command line checks it;
* :mod:`~tumbler.explore.tasks`: the computations (cells, flowing-layer islands);
* :mod:`~tumbler.explore.jobs`: one computation at a time in a worker a cancel can stop;
* :mod:`~tumbler.explore.commands`: the command lines that reproduce a view;
* :mod:`~tumbler.explore.app`: the page;
* :mod:`~tumbler.explore.server`: the server;
* :mod:`~tumbler.explore.make_default_atlas`: the script that makes the shipped atlas.
"""

from .commands import cells_command, islands_command
from .inputs import PAGE_LIMITS, cells_request, islands_request, protocol_from_text
from .jobs import Job, Runner
from .store import DEFAULT_ATLAS, cache_dir, load_npz, map_choices, open_store, save_npz
from .tasks import TASKS, cells_task, islands_task

__all__ = ["open_store", "save_npz", "load_npz", "DEFAULT_ATLAS", "cache_dir", "map_choices",
           "protocol_from_text", "cells_request", "islands_request", "PAGE_LIMITS", "cells_task", "islands_task",
           "TASKS", "Runner", "Job", "cells_command", "islands_command", "serve"]


def serve(*args, **kwargs):
    """Serve the explorer (:func:`tumbler.explore.server.serve`; needs the ``explore`` extra)."""
    from .server import serve as _serve

    return _serve(*args, **kwargs)
