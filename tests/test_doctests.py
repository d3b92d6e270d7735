"""Run the docstring examples of the library modules."""

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ["pwi_geom"]


def _modules():
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        yield pkg
        for info in pkgutil.iter_modules(mod.__path__):
            yield f"{pkg}.{info.name}"


@pytest.mark.parametrize("name", sorted(_modules()))
def test_doctests(name):
    import matplotlib
    matplotlib.use("Agg")
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0
