"""One validator of float points, pwi_geom.check_points_in, for the two
domains of the project: the lower unit hemisphere (the piecewise isometry)
and the lower half ball (the flowing layer).  It returns the (n, 3) array,
refuses NaN, a wrong shape and points outside the domain with a message that
names the parameter and the domain, and clips nothing; the old validators
keep working one release with a DeprecationWarning."""

import numpy as np
import pytest

from pwi_geom import check_points_in
from pwi_geom.validation import DOMAIN_TOL, POINT_DOMAINS

BOTTOM = [0.0, -1.0, 0.0]
INSIDE = [0.1, -0.5, 0.2]  # in the half ball, not on the sphere


def _unit(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x /= np.linalg.norm(x, axis=1)[:, None]
    x[:, 1] = -np.abs(x[:, 1])
    return x


@pytest.mark.parametrize("domain", POINT_DOMAINS)
def test_one_point_and_many_points_give_an_n_by_3_array(domain):
    one = check_points_in(BOTTOM, domain)
    assert one.shape == (1, 3) and one.dtype == np.float64 and one.tolist() == [BOTTOM]
    for n in (0, 5, 200):  # 200: the compiled pass of large inputs
        pts = _unit(n)
        out = check_points_in(pts, domain)
        assert out.shape == (n, 3) and out.flags.c_contiguous and np.array_equal(out, pts)
    assert check_points_in(np.asfortranarray(_unit(7)), domain).flags.c_contiguous
    assert check_points_in([BOTTOM, BOTTOM], domain).shape == (2, 3)  # nested lists


def test_the_half_ball_takes_the_inside_the_hemisphere_does_not():
    assert check_points_in(INSIDE, "half_ball").tolist() == [INSIDE]
    assert check_points_in([0.0, 0.0, 0.0], "half_ball").tolist() == [[0.0, 0.0, 0.0]]
    with pytest.raises(ValueError, match=r"points must lie on the unit sphere \(\|p\| = 1 within 1e-09\); point 0 "
                                         r"has \|p\| = 0\.7"):
        check_points_in([0.0, -0.7, 0.0], "hemisphere")


@pytest.mark.parametrize("domain", POINT_DOMAINS)
@pytest.mark.parametrize("n", [1, 100])  # the messages after the numpy checks and after the compiled pass
def test_bad_points_are_refused_naming_the_parameter_and_the_domain(domain, n):
    where = "lower half ball |p| <= 1, y <= 0" if domain == "half_ball" else "lower hemisphere"
    good = _unit(n)
    cases = [
        ([np.nan, -1.0, 0.0], "NaN or infinite"),
        ([np.inf, -1.0, 0.0], "NaN or infinite"),
        ([0.0, 0.5, -np.sqrt(0.75)], where),  # above the free surface
        ([0.0, -1.5, 0.0], where if domain == "half_ball" else "unit sphere"),  # outside the ball
    ]
    for bad, match in cases:
        pts = good.copy()
        pts[-1] = bad
        with pytest.raises(ValueError, match=match) as e:
            check_points_in(pts, domain, "seeds")
        msg = str(e.value)
        assert msg.startswith("seeds ") and f"point {n - 1}" in msg, msg


@pytest.mark.parametrize("domain", POINT_DOMAINS)
def test_wrong_shapes_and_kinds(domain):
    for bad in (np.zeros((4, 2)), np.zeros(2), np.zeros((2, 3, 3)), [[0.0, -1.0]]):
        with pytest.raises(ValueError, match=r"start must have shape \(3,\) or \(n, 3\), got"):
            check_points_in(bad, domain, "start")
    with pytest.raises(TypeError, match="real coordinates"):
        check_points_in(np.array([0, -1j, 0]), domain)
    with pytest.raises(TypeError, match="array of floats"):
        check_points_in(["a", "b", "c"], domain)
    with pytest.raises(ValueError, match=r"shape \(3,\) or \(n, 3\), got \(\)"):
        check_points_in(None, domain)


def test_the_domain_is_checked():
    with pytest.raises(ValueError, match=r"domain must be one of \('hemisphere', 'half_ball'\), got 'ball'"):
        check_points_in(BOTTOM, "ball")
    with pytest.raises(TypeError):
        check_points_in(BOTTOM)  # the domain is required: no silent default


@pytest.mark.parametrize("domain", POINT_DOMAINS)
def test_nothing_is_clipped(domain):
    """Points within the tolerance are accepted as they are; just beyond it, refused."""
    inside = np.array([[0.0, DOMAIN_TOL / 2, -1.0]])
    assert np.array_equal(check_points_in(inside, domain), inside)
    r = 1 + DOMAIN_TOL / 4
    near = np.array([[0.0, -r, 0.0]])
    assert np.array_equal(check_points_in(near, domain), near)
    with pytest.raises(ValueError):
        check_points_in([0.0, 10 * DOMAIN_TOL, -1.0], domain)
    with pytest.raises(ValueError):
        check_points_in([0.0, -(1 + 10 * DOMAIN_TOL), 0.0], domain)


def test_the_maps_use_it():
    from flowing_layer import fl_map
    from pwi_geom import Protocol, forward

    p = Protocol(57, 57)
    with pytest.raises(ValueError, match="lower hemisphere"):
        forward(np.array([[0.0, 1.0, 0.0]]), p)
    with pytest.raises(ValueError, match="lower half ball"):
        fl_map([0.0, 0.5, 0.0], p, 0.1)
    assert fl_map(INSIDE, p, 0.1).shape == (3,)  # one point in, one point out
    assert fl_map([INSIDE], p, 0.1).shape == (1, 3)


# -- the old names: one release, with a DeprecationWarning naming the new one ----------------
def test_validate_points_is_deprecated():
    from pwi_geom import validate_points

    with pytest.warns(DeprecationWarning, match="use 'check_points_in'.*'hemisphere'"):
        out = validate_points(BOTTOM)
    assert out.tolist() == [BOTTOM]
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="q must lie in the lower hemisphere"):
        validate_points([0.0, 1.0, 0.0], "q")


def test_flowing_layer_check_points_is_deprecated_and_keeps_its_return():
    from flowing_layer import check_points

    with pytest.warns(DeprecationWarning, match="use 'check_points_in'.*'half_ball'"):
        a, was_1d = check_points(INSIDE)
    assert a.tolist() == [INSIDE] and was_1d is True
    with pytest.warns(DeprecationWarning):
        a, was_1d = check_points([INSIDE, INSIDE])
    assert a.shape == (2, 3) and was_1d is False
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="seeds must lie in the lower half ball"):
        check_points([0.0, 0.5, 0.0], "seeds")
