"""Run the docstring examples of the library modules."""

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ["pwi_geom", "flowing_layer", "diffusion", "tumbler"]


def _modules():
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        yield pkg
        for info in pkgutil.walk_packages(mod.__path__, prefix=f"{pkg}."):
            if not info.name.endswith("__main__"):
                yield info.name


@pytest.mark.parametrize("name", sorted(_modules()))
def test_doctests(name):
    import matplotlib
    matplotlib.use("Agg")
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0


# modules whose docstrings must hold examples (a deleted example fails here)
WITH_EXAMPLES = ["flowing_layer", "flowing_layer.flow", "flowing_layer.section", "flowing_layer.plotting",
                 "diffusion", "tumbler.reproduce"]


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_has_examples(name):
    mod = importlib.import_module(name)
    finder = doctest.DocTestFinder()
    assert sum(len(t.examples) for t in finder.find(mod)) > 0
