"""Poincare sections: seeding, bookkeeping of blue/red, npz files, plots."""

import json
import math
import os

import numpy as np
import pytest

from pwi_geom import Protocol
import flowing_layer as fl

P = Protocol(57, 57)


def test_seeds_on_layer_interface_and_sphere():
    for iface in ("paper", "balanced", "conservative"):
        s = fl.section_seeds(0.15, 0.9, 64, interface=iface)
        assert s.shape == (64, 3)
        assert np.allclose(np.linalg.norm(s, axis=1), 0.9, atol=1e-14)
        d = fl.layer_thickness(s, 0.15, interface=iface)
        assert np.allclose(s[:, 1], -d, atol=1e-14)
        # evenly spaced around the vertical axis
        ang = np.sort(np.arctan2(s[:, 2], s[:, 0]))
        assert np.allclose(np.diff(ang), 2 * math.pi / 64)


def test_seed_argument_is_reproducible():
    a = fl.section_seeds(0.1, 0.9, 10, seed=3)
    b = fl.section_seeds(0.1, 0.9, 10, seed=3)
    c = fl.section_seeds(0.1, 0.9, 10, seed=4)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    s1 = fl.poincare_section(P, 0.1, tracers=7, iterations=3, seed=3)
    s2 = fl.poincare_section(P, 0.1, tracers=7, iterations=3, seed=3)
    assert np.array_equal(s1.blue, s2.blue) and np.array_equal(s1.red, s2.red)


def test_blue_and_red_bookkeeping():
    eps, n, it = 0.15, 50, 12
    sec = fl.poincare_section(P, eps, tracers=n, iterations=it)
    blue, red = sec
    assert blue.dtype == np.float32 and red.dtype == np.float32
    assert blue.shape == red.shape == (it + 1, n, 3)
    seeds = fl.section_seeds(eps, 0.9, n)
    assert np.array_equal(blue[0], seeds.astype(np.float32))
    assert np.array_equal(red[0], seeds.astype(np.float32))
    w = fl.flow(seeds, P, "W", eps, P.actions[1].theta)
    for k in (1, 2, 7, it):
        np.testing.assert_allclose(blue[k], fl.fl_map(seeds, P, eps, k), atol=2e-6)
        np.testing.assert_allclose(red[k], fl.fl_map(w, P, eps, k - 1), atol=2e-6)
    # red is the same set of seeds half an iteration later: U(red seeds) is not blue[1]
    assert not np.allclose(red[1], blue[1], atol=1e-3)


def test_eps0_section_stays_on_the_sphere():
    sec = fl.poincare_section(P, 0.0, tracers=40, iterations=30)
    for arr in sec:
        assert np.allclose(np.linalg.norm(arr.astype(float), axis=2), 0.9, atol=1e-6)


def test_section_tracers_stay_in_the_domain():
    sec = fl.poincare_section(Protocol(45, 45), 0.2, tracers=200, iterations=100)
    for arr in sec:
        assert np.all(np.linalg.norm(arr.astype(float), axis=2) <= 1 + 1e-6)
        assert np.all(arr[..., 1] <= 0)


def test_save_load_round_trip(tmp_path):
    sec = fl.poincare_section(P, 0.12, tracers=9, iterations=4, seed=1, interface="conservative")
    path = tmp_path / "sec.npz"
    fl.save_section(sec, path)
    assert sorted(os.listdir(tmp_path)) == ["sec.npz"]  # no temporary left behind
    back = fl.load_section(path)
    assert np.array_equal(back.blue, sec.blue) and np.array_equal(back.red, sec.red)
    assert back.protocol == P and back.eps == 0.12 and back.radius == 0.9
    assert back.interface == "conservative" and back.seed == 1
    with np.load(path) as z:
        assert z["blue"].dtype == np.float32 and z["blue"].shape == (5, 9, 3)
        meta = json.loads(str(z["meta"]))
        assert meta["protocol"]["theta_z"] == "57"


def test_load_rejects_bad_files(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, blue=np.zeros((2, 3, 3), np.float32))
    with pytest.raises(ValueError, match="red"):
        fl.load_section(bad)
    np.savez(bad, blue=np.zeros((2, 3, 3), np.float32), red=np.zeros((2, 4, 3), np.float32))
    with pytest.raises(ValueError, match="shape"):
        fl.load_section(bad)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(ValueError):
        fl.load_section(junk)
    with pytest.raises(OSError):
        fl.save_section(fl.poincare_section(P, 0.1, tracers=2, iterations=1), tmp_path / "no" / "x.npz")


@pytest.mark.parametrize("kw, match", [
    (dict(radius=0.1), "radius"), (dict(radius=1.2), "radius"), (dict(radius=float("nan")), "radius"),
    (dict(tracers=0), "tracers"), (dict(iterations=-1), "iterations"), (dict(seed=-2), "seed"),
])
def test_bad_section_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        fl.poincare_section(P, 0.15, **kw)


def test_plots(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from flowing_layer.plotting import plot_layer_view, plot_section, plot_section_figure

    sec = fl.poincare_section(P, 0.15, tracers=30, iterations=20)
    plot_section(sec)
    plot_layer_view(sec)
    out = tmp_path / "fig.png"
    plot_section_figure(sec, out, cells=True)
    assert out.stat().st_size > 1000
    with pytest.raises(ValueError, match="view"):
        plot_section(sec, view="top")
    # polygon cells (the quarters of (90, 90)) in the overlay
    sec90 = fl.poincare_section(Protocol(90, 90), 0.1, tracers=20, iterations=10)
    plot_section(sec90, cells=True)


def test_sigterm_during_the_npz_write_leaves_no_file(tmp_path, monkeypatch, capsys):
    """A scheduler's SIGTERM in the middle of writing: exit 143, no result, no temporary file."""
    import os
    import signal

    from tumbler.cli import main

    real = np.savez_compressed

    def killed(fh, **arrays):
        real(fh, **arrays)  # part of the file is on disk ...
        os.kill(os.getpid(), signal.SIGTERM)  # ... when the job is stopped

    monkeypatch.setattr(np, "savez_compressed", killed)
    out = tmp_path / "s.npz"
    rc = main(["section", "57", "57", "--eps", "0.1", "--tracers", "20", "--iterations", "3", "--npz", str(out)])
    assert rc == 143 and "terminated" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is not None
