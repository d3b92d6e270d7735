"""The symmetry classes of an atlas grid (``representatives``, vectorised)
against a plain loop over the exact keys of ``orbit_keys``."""

import random
from fractions import Fraction

import numpy as np
import pytest

from tumbler.atlas import orbit_keys
from tumbler.atlas.core import representatives


def _reference(tz_values, tx_values, G_values, symmetry=True, exchange=True):
    """The definition: the first grid point of the least conjugate key present."""
    shape = (len(tz_values), len(tx_values), len(G_values))
    first, keys = {}, []
    for i, tz in enumerate(tz_values):
        for j, tx in enumerate(tx_values):
            for k, G in enumerate(G_values):
                key = orbit_keys(tz, tx, G)[0]
                keys.append(key)
                first.setdefault(key, (i * shape[1] + j) * shape[2] + k)
    rep = []
    for key in keys:
        cands = [c for c in orbit_keys(key[1], key[2], key[0], exchange) if c in first] if symmetry else [key]
        rep.append(first[min(cands)])
    return np.array(rep).reshape(shape)


def _axis(rng, n, pool):
    return sorted(rng.sample(pool, n))


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("exchange", [True, False])
def test_vectorised_classes_equal_the_definition(seed, exchange):
    rng = random.Random(seed)
    # angles beyond [0, 180) and fractions, so that values coincide modulo 180
    pool = [Fraction(k, d) for k in range(-200, 400, 7) for d in (1, 2, 3)]
    tz, tx = _axis(rng, rng.randint(1, 9), pool), _axis(rng, rng.randint(1, 9), pool)
    G = sorted(rng.sample([Fraction(k) for k in (30, 45, 60, 90, 120, 135, 150)] + [Fraction(115, 2)],
                          rng.randint(1, 4)))
    got = representatives(tz, tx, G, exchange=exchange)
    assert np.array_equal(got, _reference(tz, tx, G, exchange=exchange))


def test_large_denominators_take_the_exact_path():
    # a common denominator beyond int64: the ranks come from sorted Fractions
    tz = [Fraction(1, 10 ** 13 + 37), Fraction(179) + Fraction(10 ** 13 + 36, 10 ** 13 + 37), Fraction(57)]
    tx = [Fraction(57), Fraction(123), Fraction(1, 10 ** 11 + 3)]
    G = [Fraction(90)]
    assert np.array_equal(representatives(tz, tx, G), _reference(tz, tx, G))


def test_no_symmetry_is_every_point_itself():
    r = representatives([1, 2], [3, 4, 5], [90], symmetry=False)
    assert r.ravel().tolist() == list(range(6))


def test_a_million_points_are_classed_at_numpy_speed():
    """A 1000 x 1000 grid (the atlas's limit without --yes): the classes of the
    G = 90 square are the octants of the fundamental domain."""
    ang = [Fraction(k, 10) for k in range(1000)]  # 0 to 99.9 degrees
    rep = representatives(ang, ang, [90])
    assert rep.shape == (1000, 1000, 1)
    i, j = np.unravel_index(rep[..., 0], (1000, 1000))
    # every representative is the lesser of the pair (exchange), on the grid
    assert np.all(i.ravel() <= j.ravel())
    assert rep[300, 200, 0] == rep[200, 300, 0] == 200 * 1000 + 300
