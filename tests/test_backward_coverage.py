"""The sampled coverage Phi of the backward pixel method (compiled kernel and numpy reference)."""

import math

import numpy as np
import pytest

from pwi_geom import BackwardSampler, Protocol, backward_coverage, backward_hits, lambert_pixels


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


@pytest.mark.parametrize("lanes, block", [(1, 1), (3, 5), (4, 1), (64, 16)])
@pytest.mark.parametrize("protocol, aligned", [(Protocol(57, 57), False), (Protocol(57, 57), True),
                                               (Protocol(45, 0), True), (Protocol(30, 60, axis_angle=60), False)],
                         ids=["57-57", "57-57-aligned", "identity-W-aligned", "G60"])
def test_lane_kernel_equals_numpy_reference_state_by_state(protocol, aligned, lanes, block):
    """The lane kernel against the numpy reference: the iteration of every first hit, the point of
    every pixel not hit, the pixel-iterations, for lane counts below, at and above the vector width,
    blocks that do not divide the iterations, a drain with fewer pixels than lanes (the 4-lane
    variant: the chunk empties while lanes are in flight), several chunks and a continued run;
    the general kernel and the aligned one (G = 90: 2 x 2 products), which must give the same
    floats as the general arithmetic (up to the sign of a zero)."""
    from pwi_geom._coverage_kernels import is_aligned, make_backward_kernel, pack_actions
    from pwi_geom.backward_coverage import _inverse_arrays

    ref = BackwardSampler(protocol, 3e-3, 40, method="numpy").run(7).run(61)
    pts = ref.points.copy()
    state, hit = pts.copy(), np.zeros(len(pts), dtype=np.int32)
    kern = make_backward_kernel(False, lanes, block, aligned)
    packed = pack_actions(*_inverse_arrays(protocol))
    assert is_aligned(packed[0], packed[1]) == (protocol.axis_angle == 90)
    w = kern(state, hit, np.arange(len(pts)), 0, 7, math.sin(3e-3), *packed, 3)
    w += kern(state, hit, np.flatnonzero(hit == 0), 7, 61, math.sin(3e-3), *packed, 5)
    assert np.array_equal(hit, ref.hit_at)
    assert 0 < np.count_nonzero(hit) or protocol.theta_x == 0
    live = hit == 0
    # numpy's matrix products may round differently: the states agree to rounding
    assert live.any() and np.allclose(state[live], ref.state[live], rtol=0, atol=1e-12)
    assert w == ref.work
    # a handful of pixels (fewer than the lanes) through one chunk, against a plain Python loop
    # of the first version's arithmetic (the same products and sums in the same order): equal floats
    few = np.arange(0, len(pts), 97)
    s2, h2 = pts.copy(), np.zeros(len(pts), dtype=np.int32)
    kern(s2, h2, few, 0, 61, math.sin(3e-3), *packed, 1)
    coef, nrm = packed[0], packed[1]
    for i in few:
        x, t_hit = list(pts[i]), 0
        for t in range(1, 62):
            for a in (1, 0):
                s = nrm[a, 0] * x[0] + nrm[a, 1] * x[1] + nrm[a, 2] * x[2]
                M = coef[a, 1 if s > 0.0 else 0]
                x = [M[0] * x[0] + M[1] * x[1] + M[2] * x[2], M[3] * x[0] + M[4] * x[1] + M[5] * x[2],
                     M[6] * x[0] + M[7] * x[1] + M[8] * x[2]]
                if abs(x[1]) < math.sin(3e-3):
                    t_hit = t
                    break
            if t_hit:
                break
        assert h2[i] == t_hit
        assert t_hit or list(s2[i]) == x
