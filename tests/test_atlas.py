"""The protocol atlas: values equal `tumbler cells`, symmetry against direct
computation, certified periodicity, JSON, one-line errors."""

import json
import math

import numpy as np
import pytest

from pwi_geom import Protocol
from tumbler.atlas import atlas, atlas_json, orbit_keys, protocol_summary
from tumbler.cli import main


def _cells_json(capsys, tz, tx, G, P, A, sense="paper"):
    rc = main(["cells", str(tz), str(tx), "--axis-angle", str(G), "--sense", sense, "--max-period", str(P),
               "--min-area", str(A), "--json", "--no-progress"])
    assert rc == 0
    return json.loads(capsys.readouterr().out)


def test_atlas_json_equals_tumbler_cells_protocol_by_protocol(capsys):
    P, A = 6, 1e-3
    rc = main(["atlas", "--theta-z", "30:90:30", "--theta-x", "57:90:33", "--axis-angle", "90",
               "--max-period", str(P), "--min-area", str(A), "--json", "--no-progress"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "NaN" not in out and "Infinity" not in out
    d = json.loads(out)
    assert d["grid"] == {"theta_z": [30.0, 60.0, 90.0], "theta_x": [57.0, 90.0], "axis_angle": [90.0]}
    assert len(d["protocols"]) == 6
    for p in d["protocols"]:
        c = _cells_json(capsys, int(p["theta_z"]), int(p["theta_x"]), 90, P, A)
        cells = c["cells"]
        assert p["computed"] is True  # all in the fundamental domain [0, 90]^2
        if p["periodic"]:  # certified periodic: exactly 0; the cells' bound is within rounding of it
            assert p["coverage_upper"] == 0.0 and 0 <= c["coverage_upper"] < 1e-12
        else:
            assert p["coverage_upper"] == c["coverage_upper"]
        assert p["n_cells"] == len(cells)
        assert p["n_orbits"] == len({x["orbit"] for x in cells})
        lo, hi = p["cells_area_interval_sr"]
        assert lo <= math.fsum(x["area_interval_sr"][0] for x in cells) + 1e-15
        assert hi >= math.fsum(x["area_interval_sr"][1] for x in cells) - 1e-15
        assert hi - lo < 1e-12
        if cells:
            big = max(cells, key=lambda x: x["area_sr"])
            assert p["largest"] == {k: big[k] for k in ("period", "area_sr", "radius_deg", "shape")}
        else:
            assert p["largest"] is None
    # (90, 90) is the paper's periodic protocol
    p9090 = [p for p in d["protocols"] if p["theta_z"] == 90 and p["theta_x"] == 90][0]
    assert p9090["periodic"] is True and p9090["periodic_period"] == 2


def test_orbit_keys_are_the_four_mirrors():
    assert orbit_keys(30, 50, 60) == [(60, 30, 50), (120, 30, 130), (120, 150, 50), (60, 150, 130)]
    assert orbit_keys(0, 90, 90)[3] == (90, 0, 90)  # 180 - 0 = 0 mod 180


def _same(a, b):
    for k in ("n_cells", "n_orbits", "periodic", "periodic_period"):
        assert a[k] == b[k], k
    assert math.isclose(a["coverage_upper"], b["coverage_upper"], rel_tol=1e-12, abs_tol=1e-14)
    for x, y in zip(a["cells_area_interval_sr"], b["cells_area_interval_sr"]):
        assert math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-14)
    if a["largest"] is None:
        assert b["largest"] is None
    else:
        assert a["largest"]["period"] == b["largest"]["period"]
        assert a["largest"]["shape"] == b["largest"]["shape"]
        assert math.isclose(a["largest"]["area_sr"], b["largest"]["area_sr"], rel_tol=1e-12)


@pytest.mark.parametrize("sense", ["paper", "right"])
def test_symmetry_filled_points_equal_direct_computation(sense):
    P, A = 5, 1e-3
    tz, tx, G = [40, 140], [50, 130], [60, 120]
    ds = atlas(tz, tx, G, sense=sense, max_period=P, min_area=A)
    d = atlas_json(ds)
    assert sum(p["computed"] for p in d["protocols"]) == 2  # one per conjugacy class
    for p in d["protocols"]:
        direct = protocol_summary(Protocol(p["theta_z"], p["theta_x"], p["axis_angle"], sense), P, A)
        _same(p, direct)
    # the test can fail: a protocol that is not a mirror image differs
    a = protocol_summary(Protocol(40, 50, 60, sense), P, A)
    b = protocol_summary(Protocol(40, 130, 60, sense), P, A)
    assert (a["n_cells"], a["coverage_upper"]) != (b["n_cells"], b["coverage_upper"])


def test_symmetry_at_g90_fills_three_quarters():
    ds = atlas([45, 135], [30, 150], [90], max_period=3, min_area=1e-3)
    assert int(ds.computed.sum()) == 1
    ref = protocol_summary(Protocol(135, 150), 3, 1e-3)
    got = atlas_json(ds)["protocols"][-1]
    assert got["computed"] is False
    _same(got, ref)


def test_no_symmetry_computes_everything():
    ds = atlas([45, 135], [30], [90], max_period=2, min_area=1e-3, symmetry=False)
    assert bool(ds.computed.all())


def test_dataset_units_and_completeness():
    ds = atlas([57], [57], [90], max_period=3, min_area=1e-3)
    assert set(ds.coverage_upper.dims) == {"theta_z", "theta_x", "axis_angle"}
    assert ds.theta_z.attrs["units"] == "degree"
    assert ds.largest_area_sr.attrs["units"] == "sr"
    assert ds.attrs["completeness"] == "all cells of period <= 3 and area >= 0.001 sr"
    assert ds.attrs["max_period"] == 3


def test_certified_periodic_exact():
    assert protocol_summary(Protocol(90, 90), 4, 1e-4)["periodic_period"] == 2
    s = protocol_summary(Protocol(57, 57), 6, 1e-4)
    assert s["periodic"] is False and s["periodic_period"] == 0
    # one axis turned by 45 degrees: f^4 is a half turn of the bed, the identity map
    s = protocol_summary(Protocol(0, 45), 4, 1e-4)
    assert s["periodic"] is True and s["periodic_period"] == 4
    lo, hi = s["cells_area_interval_sr"]
    assert lo <= 2 * math.pi <= hi
    # ... and not before period 4
    assert protocol_summary(Protocol(0, 45), 3, 1e-4)["periodic"] is False


def test_phi_and_fl_in_atlas():
    ds = atlas([90], [90], [90], max_period=2, min_area=1e-3, phi=True, phi_surface_distance=0.02, phi_iterations=6,
               phi_pixels=60)
    from pwi_geom import backward_coverage

    assert float(ds.phi.squeeze()) == backward_coverage(Protocol(90, 90), 0.02, 6, 60)
    out = atlas_json(ds)
    assert "phi" in out["protocols"][0]
    # JSON speaks the library's names; the store's attribute keeps the key of atlas format 2
    assert out["phi_settings"] == {"surface_distance": 0.02, "iterations": 6, "pixels": 60}
    assert json.loads(ds.attrs["phi"]) == {"eps": 0.02, "iterations": 6, "pixels": 60}


def test_the_cells_area_interval_is_named_as_an_interval():
    ds = atlas([90], [90], [90], max_period=2, min_area=1e-3)
    p = atlas_json(ds)["protocols"][0]
    assert "cells_area_sr" not in p
    lo, hi = p["cells_area_interval_sr"]
    assert (lo, hi) == (float(ds.cells_area_lo_sr.squeeze()), float(ds.cells_area_hi_sr.squeeze()))
    assert lo <= 2 * math.pi <= hi


@pytest.mark.parametrize("rng, word", [
    ("10:5:1", "below START"), ("0:10:0", "STEP must be > 0"), ("0:10:-1", "STEP must be > 0"),
    ("a:b:c", "with numbers"), ("", "empty"), ("0:90", "START:STOP:STEP"), ("1:2:3:4", "START:STOP:STEP"),
    ("0:90:25", "use STOP 75 or 100"), ("1e400", "[-1000000, 1000000] degrees")])
def test_bad_ranges_one_line(capsys, rng, word):
    rc = main(["atlas", "--theta-z", rng, "--theta-x", "0", "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and word in err and "--theta-z" in err


def test_bad_axis_angle_and_huge_grid(capsys):
    assert main(["atlas", "--theta-z", "0", "--theta-x", "0", "--axis-angle", "0:180:30"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "(0, 180)" in err
    assert main(["atlas", "--theta-z", "0:180:0.1", "--theta-x", "0:180:0.1", "--axis-angle", "90:91:1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--yes" in err


def test_range_includes_stop_exactly():
    from tumbler.cli.atlas import parse_range

    assert [float(v) for v in parse_range("0:1:0.1", "--theta-z")] == [k / 10 for k in range(11)]
    assert [str(v) for v in parse_range("0:1:1/3", "--theta-z")] == ["0", "1/3", "2/3", "1"]


def test_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    out = tmp_path / "a.png"
    assert main(["atlas", "--theta-z", "45:90:45", "--theta-x", "57:90:33", "--max-period", "3",
                 "--plot", str(out), "--no-progress"]) == 0
    assert out.stat().st_size > 1000
    assert not np.any([p.name.endswith(".tmp.png") for p in tmp_path.iterdir()])


def test_fl_islands_in_atlas_equal_find_islands():
    from flowing_layer import find_islands

    opts = {"grid": 400, "boundary": False}
    ds = atlas([57], [57], [90], max_period=2, min_area=1e-3, eps=[0.15], fl_max_period=3, fl_options=opts)
    fl = atlas_json(ds)["protocols"][0]["fl"]
    isl = [i for i in find_islands(Protocol(57, 57), 0.15, max_period=3, radius=0.9, **opts)
           if i.kind == "elliptic"]
    assert len(fl) == 1 and fl[0]["eps"] == 0.15
    assert fl[0]["n_orbits"] == len({i.orbit for i in isl}) > 0
    assert ds.fl_n_orbits.dims == ("theta_z", "theta_x", "axis_angle", "eps")
    assert json.loads(ds.attrs["atlas_parameters"])["fl_options"] == opts


def test_fl_total_island_area_is_the_union_not_the_sum():
    from diffusion import DiscRegion
    from tumbler.atlas.core import union_area_sr

    big = DiscRegion([0, -1, 0], 0.5)
    inner = DiscRegion([0.2, -1, 0], 0.1)            # nested in big: adds nothing
    apart = DiscRegion([1, -0.3, 0], 0.2)            # disjoint: adds its area
    assert union_area_sr([inner, big]) == big.area_sr                     # nested: counted once
    assert union_area_sr([big, inner, apart]) == big.area_sr + apart.area_sr  # disjoint: exactly the sum
    half = DiscRegion([0.5, -1, 0], 0.3)                                # half over the edge of big
    assert big.area_sr < union_area_sr([big, half]) < big.area_sr + half.area_sr
    tiny_in, tiny_out = DiscRegion([0, -1, 0], 1e-4), DiscRegion([1, -0.3, 0.5], 1e-4)  # below the spacing
    assert union_area_sr([big, tiny_in, tiny_out]) == big.area_sr + tiny_out.area_sr
    assert union_area_sr([]) == 0.0
    # on a protocol whose islands are disjoint the union is their total (within the area errors)
    from flowing_layer import find_islands

    opts = {"grid": 1500}
    isl = [i for i in find_islands(Protocol(57, 57), 0.15, max_period=3, radius=0.9, **opts)
           if i.kind == "elliptic"]
    assert len(isl) >= 3
    tot = math.fsum(i.area_sr for i in isl)
    err = math.fsum(i.area_error_sr for i in isl) + 0.01
    assert union_area_sr(isl) == pytest.approx(tot, abs=err)


def test_text_summary_names_the_two_axis_extremes(capsys):
    args = ["atlas", "--theta-z", "0:90:45", "--theta-x", "45:90:45", "--max-period", "4", "--min-area", "1e-3",
            "--no-progress"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert main(args + ["--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    two = [p for p in d["protocols"] if p["theta_z"] % 180 and p["theta_x"] % 180]
    # (0, 45) and (0, 90) are single-axis, periodic and bound 0: not the interesting minimum
    assert "certified periodic: 3 of 6, 1 of them turning about both axes: (theta_z, theta_x, G) = (90, 90, 90)" \
        in text
    least = min((p for p in two if not p["periodic"]), key=lambda p: p["coverage_upper"])
    assert (f"least coverage bound of a non-periodic two-axis protocol: {least['coverage_upper']:.6f} at "
            f"(theta_z, theta_x, G) = ({least['theta_z']:g}, {least['theta_x']:g}, 90)") in text


def test_workers_beyond_the_usable_cpus_refused_before_computing(capsys, tmp_path):
    from diffusion import default_workers

    n = default_workers()
    out = tmp_path / "w.zarr"
    rc = main(["atlas", "--theta-z", "0:90:5", "--theta-x", "0", "--max-period", "2", "--workers", str(n + 1),
               "--out", str(out), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--workers" in err and f"use --workers 1 .. {n}" in err
    assert not out.exists()
    with pytest.raises(ValueError, match="workers must be an integer in"):
        atlas([0, 45], [0], workers=n + 1)


@pytest.mark.parametrize("opt, path", [("--plot", "/proc/atlas.png"), ("--out", "/proc/atlas.zarr")])
def test_output_in_a_folder_where_nothing_can_be_created_refused_first(capsys, monkeypatch, opt, path):
    """os.access says yes to root for /proc; a probe file says no, before computing."""
    import tumbler.atlas

    def never(*a, **k):
        raise AssertionError("computed before the output path was checked")

    monkeypatch.setattr(tumbler.atlas, "atlas", never)
    rc = main(["atlas", "--theta-z", "0:90:5", "--theta-x", "0:90:5", "--max-period", "16", opt, path,
               "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{opt} {path}: cannot create a file in folder /proc" in err


def test_runs_that_cannot_fit_are_refused_before_computing(capsys, monkeypatch, tmp_path):
    import diffusion.resources

    monkeypatch.setattr(diffusion.resources, "available_memory", lambda: 10 ** 9)  # a 1 GB machine
    out = tmp_path / "m.zarr"
    rc = main(["atlas", "--theta-z", "45", "--theta-x", "45", "--max-period", "2", "--phi", "--phi-pixels", "4000",
               "--out", str(out), "--no-progress"])
    assert rc == 2 and not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not enough memory" in err and "1 GB available" in err
    # more than a day: refused unless --yes
    rc = main(["atlas", "--theta-z", "0:180:1", "--theta-x", "0:180:1", "--phi", "--phi-pixels", "1000",
               "--phi-iterations", "1000000", "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "would take at least" in err and "--yes" in err
    with pytest.raises(ValueError, match="confirm=True"):
        atlas(range(180), range(180), phi=True, phi_iterations=10 ** 6, phi_pixels=1000)


def test_bounds_are_shares():
    """coverage_upper is a share: exactly 1 with no cell, exactly 0 when certified periodic."""
    from pwi_geom import coverage_upper

    assert coverage_upper([]) == 1.0
    s = protocol_summary(Protocol(90, 90), 2, 1e-3)
    assert s["periodic"] and s["coverage_upper"] == 0.0
    ds = atlas(range(0, 91, 15), range(0, 91, 15), max_period=6, min_area=1e-3)
    c = ds.coverage_upper.values
    assert np.all((c >= 0) & (c <= 1))


def test_phi_settings_without_phi_refused(capsys):
    assert main(["atlas", "--theta-z", "45", "--theta-x", "45", "--phi-pixels", "50", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--phi-pixels" in err and "--phi" in err


def test_grid_must_increase_and_islands_settings_are_recorded():
    with pytest.raises(ValueError, match="theta_z must be increasing"):
        atlas([90, 45], [57], max_period=2)
    ds = atlas([57], [57], max_period=2, min_area=1e-2, eps=[0.15], fl_max_period=2,
               fl_options={"grid": 300, "boundary": False})
    fl_set = atlas_json(ds)["fl_settings"]
    assert fl_set["max_period"] == 2 and fl_set["section_radius"] == 0.9 and fl_set["eps"] == [0.15]
    assert fl_set["find_islands_options"] == {"boundary": False, "grid": 300}


def test_angles_off_the_half_turn_say_how_they_are_computed(capsys):
    assert main(["atlas", "--theta-z", "-57", "--theta-x", "57", "--max-period", "3", "--min-area", "1e-3",
                 "--json", "--no-progress"]) == 0
    cap = capsys.readouterr()
    assert "--theta-z -57 is computed as 123" in cap.err
    p = json.loads(cap.out)["protocols"][0]
    ref = protocol_summary(Protocol(123, 57), 3, 1e-3)
    assert p["theta_z"] == -57.0 and p["coverage_upper"] == ref["coverage_upper"]
