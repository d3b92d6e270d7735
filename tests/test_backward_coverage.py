"""The sampled coverage Phi of the backward pixel method (compiled kernel and numpy reference)."""

import math

import numpy as np
import pytest

from pwi_geom import Protocol, backward_coverage, backward_hits, lambert_pixels


def test_lambert_pixels_equal_area_and_on_hemisphere():
    pts, idx = lambert_pixels(64)
    assert np.allclose(np.linalg.norm(pts, axis=1), 1)
    assert np.all(pts[:, 1] <= 0)
    # equal-area: the share of pixels with y < -1/2 is the share of the cap's area, 1/2
    frac = np.mean(pts[:, 1] < -0.5)
    assert abs(frac - 0.5) < 0.02
    # the pixel count inside the disc is about pi/4 of the square
    assert abs(idx.size / 64 ** 2 - math.pi / 4) < 0.01


@pytest.mark.parametrize("method", ["numba", "numpy"])
def test_phi_9090_is_share_within_eps_of_quarter_boundaries(method):
    """(90, 90) tiles the bed with four invariant quarters whose edges are the
    great circles x = 0, z = 0 and the rim; f^2 turns each quarter by a third
    of a turn, so a pixel comes within eps of the free surface iff it is
    within eps of a quarter boundary."""
    eps = 0.02
    phi = backward_coverage(Protocol(90, 90), surface_distance=eps, iterations=6, pixels=120, method=method)
    pts, _ = lambert_pixels(120)
    want = np.mean(np.min(np.abs(pts), axis=1) < math.sin(eps))
    assert phi == want
    assert 0.02 < phi < 0.2


def test_one_iteration_is_not_enough_for_9090():
    """Within one iteration a pixel near x = 0 need not reach the free surface:
    the count grows with the iterations (so the iteration bound matters)."""
    p = Protocol(90, 90)
    a = backward_coverage(p, surface_distance=0.02, iterations=1, pixels=80)
    b = backward_coverage(p, surface_distance=0.02, iterations=6, pixels=80)
    assert a < b


def test_kernel_equals_numpy_reference():
    p = Protocol(57, 57)
    a = backward_hits(p, surface_distance=1e-2, iterations=40, pixels=60, method="numba")
    b = backward_hits(p, surface_distance=1e-2, iterations=40, pixels=60, method="numpy")
    assert a.shape == (60, 60)
    assert np.array_equal(a, b)
    assert 0 < a.sum() < a.size


def test_parallel_kernel_equals_serial():
    p = Protocol(30, 60, axis_angle=60)
    a = backward_hits(p, surface_distance=1e-2, iterations=30, pixels=50, parallel=True)
    b = backward_hits(p, surface_distance=1e-2, iterations=30, pixels=50, parallel=False)
    assert np.array_equal(a, b)


def test_phi_grows_with_eps_and_iterations():
    p = Protocol(57, 57)
    a = backward_coverage(p, surface_distance=1e-3, iterations=50, pixels=80)
    b = backward_coverage(p, surface_distance=1e-2, iterations=50, pixels=80)
    c = backward_coverage(p, surface_distance=1e-2, iterations=200, pixels=80)
    assert a < b <= c


@pytest.mark.parametrize("kw, word", [({"surface_distance": 0}, "surface_distance"),
                                      ({"surface_distance": math.nan}, "surface_distance"),
                                      ({"iterations": 0}, "iterations"), ({"pixels": 1}, "pixels"),
                                      ({"method": "gpu"}, "method")])
def test_bad_arguments(kw, word):
    with pytest.raises(ValueError, match=word):
        backward_coverage(Protocol(57, 57), **{"surface_distance": 1e-3, "iterations": 5, "pixels": 10, **kw})


@pytest.mark.parametrize("kw, word", [({"pixels": 10.5}, "pixels must be an integer"),
                                      ({"iterations": True}, "iterations must be an integer"),
                                      ({"surface_distance": "0.1"}, "surface_distance must be an angle in radians")])
def test_arguments_of_the_wrong_kind(kw, word):
    with pytest.raises(TypeError, match=word):
        backward_coverage(Protocol(57, 57), **{"surface_distance": 1e-3, "iterations": 5, "pixels": 10, **kw})


def test_protocol_type_checked():
    with pytest.raises(TypeError, match="protocol"):
        backward_coverage((57, 57))
