"""The examples in the flowing_layer docstrings run and give the documented output."""

import doctest
import importlib

import pytest

MODULES = ["flowing_layer", "flowing_layer.flow", "flowing_layer.section", "flowing_layer.islands",
           "flowing_layer.plotting"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    import matplotlib

    matplotlib.use("Agg")
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0
    assert res.attempted > 0
