"""The sampled coverage outside the certified cells, the resumable kernel and converged_coverage."""

import math

import numpy as np
import pytest

from pwi_geom import (BackwardSampler, Protocol, backward_hits, converged_coverage, coverage_upper, find_cells,
                      inside_cells, lambert_pixels, sampled_coverage)
from pwi_geom.backward_coverage import _inverse_arrays

PROTOCOLS = [Protocol(57, 57), Protocol(45, 90), Protocol(60, 70, axis_angle=60), Protocol(89, 57),
             Protocol(60, 60, sense="right")]


def _depth(cell, pts):
    """Angular distance of points inside ``cell`` to its boundary (negative outside)."""
    if cell.shape == "disc":
        return cell.radius_rad - np.arccos(np.clip(pts @ cell.center_float, -1, 1))
    N = np.array([e.approx for e in cell.polygon.edges])
    return np.min(np.arcsin(np.clip(pts @ N.T, -1, 1)), axis=1)


@pytest.mark.parametrize("proto", PROTOCOLS, ids=str)
def test_skip_is_sound_and_estimate_equals_plain_method(proto):
    """Pixels deeper than eps + a margin inside a certified cell are never hit by
    the plain method (a cell is a union of orbits that keep their distance to its
    boundary, and the free surface lies outside every cell); on the pixels it
    iterates, the sampler with the skip gives exactly the plain method's hits."""
    eps, N, px = 0.01, 300, 120
    cells = find_cells(proto, max_period=10, min_area=1e-3)
    assert cells
    pts, _ = lambert_pixels(px)
    plain = BackwardSampler(proto, eps, px).run(N)
    depth = np.full(len(pts), -np.inf)
    for c in cells:
        depth = np.maximum(depth, _depth(c, pts))
    deep = depth > eps + 1e-6
    assert deep.any()
    assert not np.any(plain.hits() & deep)
    inside = inside_cells(cells, pts)
    assert np.all(depth[inside] > 0)                      # proven inside is inside
    assert np.all(inside[depth > 1e-9])                   # and nothing deeper than 1e-9 is missed
    s = BackwardSampler(proto, eps, px)
    s.skip(inside)
    s.run(N)
    assert np.array_equal(s.hits() & ~inside, plain.hits() & ~inside)
    assert not np.any(s.hit_at[inside])                   # skipped pixels were not iterated
    want = np.count_nonzero(plain.hits() & ~inside) / len(pts)
    assert s.sampled_coverage() == want == sampled_coverage(proto, cells, eps, N, px)
    assert s.work < plain.work


def test_the_band_inside_cells_is_what_phi_counts_more():
    """The plain method does hit pixels inside cells, within eps of their boundary:
    that band is the difference between Phi and the sampled coverage."""
    proto, eps, N, px = Protocol(45, 90), 0.02, 200, 120
    cells = find_cells(proto, max_period=8, min_area=1e-3)
    pts, _ = lambert_pixels(px)
    plain = BackwardSampler(proto, eps, px).run(N)
    inside = inside_cells(cells, pts)
    band = plain.hits() & inside
    assert band.any()
    depth = np.max([_depth(c, pts) for c in cells], axis=0)
    assert np.all(depth[band] <= eps + 1e-6)
    n = len(pts)
    assert round(plain.coverage() * n) - round(sampled_coverage(proto, cells, eps, N, px) * n) == band.sum()


def test_9090_sampled_coverage_is_zero_and_phi_is_not():
    p = Protocol(90, 90)
    cells = find_cells(p, 2)
    assert sampled_coverage(p, cells, surface_distance=0.02, iterations=20, pixels=120) == 0.0
    assert backward_hits(p, surface_distance=0.02, iterations=20, pixels=120).any()


@pytest.mark.parametrize("method", ["numba", "numpy"])
def test_continued_run_equals_one_run(method):
    p = Protocol(57, 57)
    a = BackwardSampler(p, 1e-2, 60, method=method).run(150)
    b = BackwardSampler(p, 1e-2, 60, method=method).run(37).run(100).run(150)
    assert np.array_equal(a.hit_at, b.hit_at)
    free = a.hit_at == 0
    assert free.any() and np.array_equal(a.state[free], b.state[free])
    assert a.work == b.work
    assert a.coverage(100) == BackwardSampler(p, 1e-2, 60, method=method).run(100).coverage()


def test_parallel_and_numpy_equal_serial_kernel():
    p = Protocol(30, 60, axis_angle=60)
    a = BackwardSampler(p, 1e-2, 70).run(120)
    b = BackwardSampler(p, 1e-2, 70, parallel=True).run(120)
    c = BackwardSampler(p, 1e-2, 70, method="numpy").run(120)
    assert np.array_equal(a.hit_at, b.hit_at) and np.array_equal(a.hit_at, c.hit_at)
    assert a.work == b.work == c.work


def _first_kernel(pts, n_iter, sin_eps, normals, mats, ident):
    """A plain-Python transcription of the first compiled kernel (same arithmetic)."""
    out = np.zeros(len(pts), dtype=np.int32)
    for i, (x0, x1, x2) in enumerate(pts.tolist()):
        for t in range(1, n_iter + 1):
            for a in (1, 0):
                if not ident[a]:
                    s = normals[a, 0] * x0 + normals[a, 1] * x1 + normals[a, 2] * x2
                    M = mats[a, 1 if s > 0.0 else 0]
                    x0, x1, x2 = (M[0, 0] * x0 + M[0, 1] * x1 + M[0, 2] * x2,
                                  M[1, 0] * x0 + M[1, 1] * x1 + M[1, 2] * x2,
                                  M[2, 0] * x0 + M[2, 1] * x1 + M[2, 2] * x2)
                if abs(x1) < sin_eps:
                    out[i] = t
                    break
            if out[i]:
                break
    return out


@pytest.mark.parametrize("proto", [Protocol(57, 57), Protocol(0, 45), Protocol(15, 15)], ids=str)
def test_kernel_hit_iterations_equal_first_kernel(proto):
    s = BackwardSampler(proto, 1e-2, 24).run(150)
    normals, mats, ident = _inverse_arrays(proto)
    want = _first_kernel(s.points, 150, math.sin(1e-2), normals, mats.tolist() and mats, ident)
    assert np.array_equal(s.hit_at, want)


def test_inside_cells_agrees_with_contains_away_from_boundaries():
    p = Protocol(57, 57)
    cells = find_cells(p, 10, 1e-3)
    pts, _ = lambert_pixels(150)
    ins = inside_cells(cells, pts)
    con = np.zeros(len(pts), bool)
    for c in cells:
        con |= c.contains(pts)
    assert np.all(con[ins]) and ins.sum() > 0
    assert ins.sum() >= con.sum() - 2        # at most pixels within 1e-13 of a boundary differ
    with pytest.raises(ValueError, match="points"):
        inside_cells(cells, np.zeros((3, 2)))


def test_converged_coverage_9090_is_exactly_zero_without_sampling():
    r = converged_coverage(Protocol(90, 90))
    assert (r["coverage_upper"], r["sampled_coverage"], r["gap"]) == (0.0, 0.0, 0.0)
    assert r["converged"] and r["periodic"] and r["periodic_period"] == 2
    assert r["iterations"] == 0 and r["pixel_iterations"] == 0 and r["stopped_by"] == []


def test_converged_coverage_small_case_matches_direct_computation():
    p = Protocol(45, 90)
    r = converged_coverage(p, tolerance=0.07, max_period_limit=20, pixels=100, start_iterations=200,
                           max_iterations=800)
    assert r["converged"] and r["gap"] <= 0.07 and r["stopped_by"] == []
    cells = find_cells(p, r["max_period"], r["min_area"])
    assert r["coverage_upper"] == coverage_upper(cells) < 0.3
    assert r["sampled_coverage"] == sampled_coverage(p, cells, r["surface_distance"], r["iterations"], r["pixels"])
    assert r["n_cells"] == len(cells)
    assert abs(r["outside_share"] - r["coverage_upper"]) < 0.01      # pixel discretisation
    h = r["history"]
    assert [x["max_period"] for x in h] == [10, 15, 20][:len(h)]
    assert all(a["coverage_upper"] >= b["coverage_upper"] for a, b in zip(h, h[1:]))


def test_converged_coverage_reports_the_caps_that_stopped_it():
    r = converged_coverage(Protocol(57, 57), tolerance=0.01, max_period_limit=12, pixels=60,
                           start_iterations=100, max_iterations=200)
    assert not r["converged"]
    assert r["stopped_by"] == ["max_period_limit", "max_iterations"]
    assert r["max_period"] == 12 and r["iterations"] == 200 and r["caps"]["pixels"] == 60
    assert r["gap"] == r["coverage_upper"] - r["sampled_coverage"] > 0.01


def test_schedule_stops_doubling_n_once_the_sampled_side_stalls():
    """N is doubled only while its last doubling gained at least stall_gain;
    the old schedule (stall_gain=0) doubles to the cap for little."""
    p, eps, px = Protocol(45, 90), 1e-3, 80
    kw = dict(tolerance=0.005, max_period_limit=15, pixels=px, surface_distance=eps, start_iterations=100, max_iterations=25600)
    old = converged_coverage(p, stall_gain=0, **kw)
    new = converged_coverage(p, **kw)  # stall_gain = tolerance / 10
    stall = new["stall_gain"]
    assert stall == 0.0005
    assert old["iterations"] == 25600 and old["stopped_by"] == ["max_period_limit", "max_iterations"]
    assert new["iterations"] < 25600 and new["stopped_by"] == ["max_period_limit", "sampled_stalled"]
    assert new["pixel_iterations"] < 0.6 * old["pixel_iterations"]  # 0.51 measured
    assert new["coverage_upper"] == old["coverage_upper"]
    # the doublings left out moved the estimate by little
    assert 0 <= old["sampled_coverage"] - new["sampled_coverage"] < 10 * stall
    # and it stopped where the last doubling gained less than stall_gain (recomputed directly)
    cells = find_cells(p, new["max_period"], new["min_area"])
    n = new["iterations"]
    assert new["sampled_coverage"] == sampled_coverage(p, cells, eps, n, px)
    assert sampled_coverage(p, cells, eps, n, px) - sampled_coverage(p, cells, eps, n // 2, px) < stall
    assert sampled_coverage(p, cells, eps, n // 2, px) - sampled_coverage(p, cells, eps, n // 4, px) >= stall


@pytest.mark.parametrize("kw, word", [({"tolerance": 0}, "tolerance"), ({"tolerance": 1.5}, "tolerance"),
                                      ({"max_period_limit": 0}, "max_period_limit"),
                                      ({"min_area_limit": 1.0}, "min_area_limit"),
                                      ({"max_iterations": 0}, "max_iterations"),
                                      ({"time_budget": -1}, "time_budget"), ({"pixels": 1}, "pixels"),
                                      ({"start_period": 50}, "start_period"), ({"surface_distance": 0}, "surface_distance"),
                                      ({"stall_gain": -0.1}, "stall_gain")])
def test_converged_coverage_bad_arguments(kw, word):
    with pytest.raises(ValueError, match=word):
        converged_coverage(Protocol(57, 57), **kw)


def test_converged_coverage_starts_at_a_max_period_limit_below_the_default_start():
    p = Protocol(45, 90)
    kw = dict(tolerance=0.3, pixels=30, max_iterations=50)
    r = converged_coverage(p, max_period_limit=4, **kw)  # the default start (10) capped at the limit
    assert r["history"][0]["max_period"] == 4 and r["max_period"] == 4
    assert converged_coverage(p, max_period_limit=4, start_period=3, **kw)["history"][0]["max_period"] == 3
    # a start given above the limit is still an error
    with pytest.raises(ValueError, match=r"start_period must be at most max_period_limit \(4\), got 5"):
        converged_coverage(p, max_period_limit=4, start_period=5, **kw)


@pytest.mark.slow
def test_5757_converges_within_002_below_046():
    r = converged_coverage(Protocol(57, 57), tolerance=0.02)
    assert r["converged"] and r["gap"] <= 0.02
    assert r["coverage_upper"] < 0.46
