"""Inputs of the flowing-layer functions that must be refused: each is a clear error."""

import numpy as np
import pytest

import flowing_layer as fl
from pwi_geom import Protocol
from tumbler.cli import main

P = Protocol(57, 57)


@pytest.mark.parametrize("dt", [0, -1, float("nan")])
def test_reference_map_rejects_bad_dt(dt):
    with pytest.raises(ValueError, match="dt"):
        fl.reference_map([[0.1, -0.5, 0.2]], P, 0.1, 1, dt=dt)


@pytest.mark.parametrize("chunk,exc", [(0, ValueError), (-2, ValueError), (2.5, TypeError)])
def test_section_rejects_bad_chunk(chunk, exc):
    with pytest.raises(exc, match="chunk"):
        fl.poincare_section(P, 0.1, tracers=3, iterations=3, chunk=chunk)


@pytest.mark.parametrize("kw,name", [({"grid": 5}, "grid"), ({"grid": 0}, "grid"), ({"n_rays": 0}, "n_rays"),
                                     ({"iterations": 0}, "iterations"), ({"radius": 1.5}, "radius"),
                                     ({"d_max": 0}, "d_max")])
def test_find_islands_rejects_bad_parameters(kw, name):
    with pytest.raises((ValueError, TypeError), match=name):
        fl.find_islands(P, 0.1, max_period=2, **kw)


def test_find_islands_accepts_numpy_radius():
    isl = fl.find_islands(P, 0.15, max_period=3, grid=400, boundary=False, radius=np.float32(0.9))
    assert isinstance(isl, list)


def test_complex_points_rejected():
    with pytest.raises(TypeError, match="complex"):
        fl.fl_map(np.array([[0.1 + 1j, -0.5, 0]]), P, 0.1)


def test_cli_memory_error_and_output_dir(capsys):
    assert main(["section", "57", "57", "--eps", "0.1", "--tracers", "10000000", "--iterations", "10000000"]) == 2
    err = capsys.readouterr().err.strip()
    assert "memory" in err and "\n" not in err
    assert main(["section", "57", "57", "--eps", "0.1", "--npz", "/nonexistent-tumbler-dir/s.npz"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_orbit_and_boundary_inputs():
    with pytest.raises(ValueError, match="radius"):
        fl.periodic_orbit(P, 0.1, [0.5, -0.5, 0.3], 3, radius=2.0)
    with pytest.raises(ValueError, match="one point"):
        fl.periodic_orbit(P, 0.1, [[0.5, -0.5, 0.3], [0.1, -0.2, 0.3]], 3)
    with pytest.raises(ValueError, match="center"):
        fl.island_boundary(P, 0.1, [2.0, 0.0, 0.0], 3)
    with pytest.raises(ValueError, match="period"):
        fl.island_boundary(P, 0.1, [0.5, -0.5, 0.3], 0)
    with pytest.raises(ValueError, match="a must"):
        fl.layer_transit_time(-0.3, 0.1, 0.15)
    with pytest.raises(ValueError, match="z must"):
        fl.layer_transit_time(0.3, float("nan"), 0.15)
