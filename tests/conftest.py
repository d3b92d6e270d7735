"""Shared test helpers, as fixtures (the tests are not a package)."""

import numpy as np
import pytest


def _same_study(r1, r2):
    """Two diffusion study results hold the same numbers, bit for bit."""
    assert np.array_equal(r1.positions, r2.positions)
    assert np.array_equal(r1.passes, r2.passes)
    for name in ("time_in", "visits", "hist", "sums", "hist_censored", "sums_censored", "hops",
                 "transitions"):
        assert np.array_equal(getattr(r1.stats, name), getattr(r2.stats, name)), name


@pytest.fixture
def same_study():
    """The comparison of two study results (``same_study(r1, r2)``)."""
    return _same_study
