"""The atlas's table of variables drives storing, filling and the JSON; the
converged coverage in the atlas (``tolerance``) equals
:func:`pwi_geom.converged_coverage` run directly, filled points included."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from pwi_geom import Protocol, converged_coverage, dumps_json
import importlib

from tumbler.atlas import atlas, atlas_json
from tumbler.cli import main

A_MOD = importlib.import_module("tumbler.atlas.atlas")
CORE = importlib.import_module("tumbler.atlas.core")

#: a tiny converged setting (seconds per protocol)
CONV = dict(tolerance=0.05, max_period_limit=12, max_iterations=800, coverage_pixels=40)


def _direct(tz, tx, G=90, sense="paper", min_area=1e-3):
    return converged_coverage(Protocol(tz, tx, G, sense), CONV["tolerance"], CONV["max_period_limit"],
                              min_area=min_area, pixels=CONV["coverage_pixels"],
                              max_iterations=CONV["max_iterations"])


def test_a_variable_added_to_the_table_is_stored_filled_and_exported(monkeypatch, tmp_path):
    """The table alone: a new entry (a value of the cells' summary) is stored,
    filled by the cells' symmetries, written to the store and to the JSON."""
    real = CORE._cells_summary

    def more(protocol, P, A):
        s = real(protocol, P, A)
        s["test_extra"] = {"twice": 2 * s["n_cells"]}
        return s

    monkeypatch.setattr(CORE, "_cells_summary", more)
    monkeypatch.setitem(A_MOD.ATLAS_VARIABLES, "test_extra_twice",
                        A_MOD.AtlasVariable("i4", -1, (), {"long_name": "twice n_cells"}, "cells",
                                            ("test_extra", "twice")))
    store = tmp_path / "a.zarr"
    ds = atlas([40, 50, 140], [40, 50], [90], max_period=4, min_area=1e-3, store=store)
    assert not ds["computed"].values.all()  # some points are filled
    assert np.array_equal(ds["test_extra_twice"].values, 2 * ds["n_cells"].values)
    assert np.array_equal(xr.open_zarr(store, consolidated=False)["test_extra_twice"].values, 2 * ds["n_cells"].values)
    for p in atlas_json(ds)["protocols"]:
        assert p["test_extra"] == {"twice": 2 * p["n_cells"]}
    # and without the entry nothing of it appears (the test can fail)
    monkeypatch.delitem(A_MOD.ATLAS_VARIABLES, "test_extra_twice")
    ds2 = atlas([40], [50], [90], max_period=4, min_area=1e-3)
    assert "test_extra_twice" not in ds2 and "test_extra" not in atlas_json(ds2)["protocols"][0]


def test_fill_follows_the_table_groups():
    """Each variable is filled from the representatives of its group's symmetries."""
    groups = {v.group for v in A_MOD.ATLAS_VARIABLES.values()}
    assert groups == set(CORE.SYMMETRY_GROUPS)
    assert CORE.SYMMETRY_GROUPS["converged"] == "mirrors"
    # every group that may be filled has its flag; the islands (none) are computed everywhere
    assert all(A_MOD.ATLAS_VARIABLES[A_MOD._flag(g)].flag for g in groups if CORE.SYMMETRY_GROUPS[g] != "none")
    ds = atlas([40, 140], [40, 50], [90], max_period=3, min_area=1e-3, phi=True, phi_pixels=20,
               phi_iterations=20)
    # (140, 50) is a mirror image of (40, 50): the cells and Phi are both filled there
    assert not ds["computed"].values[1, 1, 0] and not ds["phi_computed"].values[1, 1, 0]


def test_converged_atlas_equals_converged_coverage(tmp_path):
    """Every point, computed or filled by a mirror, equals the function run
    directly; the exchange partner is computed, not filled."""
    store = tmp_path / "c.zarr"
    ds = atlas([40, 140], [40, 65, 115], [90], max_period=4, min_area=1e-3, store=store, **CONV)
    d = atlas_json(ds)
    assert d["converged_settings"]["tolerance"] == "0.05"
    cc = ds["converged_computed"].values
    assert not cc.all() and cc.any()
    # mirrors only: (40, 65) and (65, 40) would be exchange partners; (40, 115) is the mirror of (40, 65)
    for p in d["protocols"]:
        r = _direct(p["theta_z"], p["theta_x"])
        c = p["converged"]
        for k in ("coverage_upper", "sampled_coverage", "gap", "converged", "stopped_by", "max_period",
                  "iterations", "outside_share", "min_area"):
            assert c[k] == r[k], (p["theta_z"], p["theta_x"], k)
    # the cells keep their fixed limits beside it
    assert all(p["n_cells"] >= 0 for p in d["protocols"])
    text = dumps_json(d)
    assert "NaN" not in text and json.loads(text) == d
    # the store holds the same values and a rerun continues it without computing
    again = atlas([40, 140], [40, 65, 115], [90], max_period=4, min_area=1e-3, store=store, **CONV)
    assert atlas_json(again) == d
    assert xr.open_zarr(store, consolidated=False)["coverage_gap"].values.tolist() == ds["coverage_gap"].values.tolist()


def test_converged_exchange_is_not_used():
    """With the exchange the values would be filled from (40, 65): the atlas
    computes (65, 40) directly and its value is its own."""
    ds = atlas([40, 65], [40, 65], [90], max_period=3, min_area=1e-3, **CONV)
    assert ds["converged_computed"].values[1, 0, 0] and not ds["computed"].values[1, 0, 0]
    r = _direct(65, 40)
    assert float(ds["sampled_coverage"].values[1, 0, 0]) == r["sampled_coverage"]


def test_converged_periodic_protocol_is_exactly_zero():
    ds = atlas([90], [90], [90], max_period=3, min_area=1e-3, **CONV)
    c = atlas_json(ds)["protocols"][0]["converged"]
    assert c["coverage_upper"] == 0.0 and c["sampled_coverage"] == 0.0 and c["converged"] is True
    assert c["stopped_by"] == [] and c["iterations"] == 0


@pytest.mark.parametrize("kw, msg", [
    (dict(tolerance=0), r"tolerance must be a number in \(0.0, 1.0\]"),
    (dict(tolerance=0.02, max_period_limit=0), r"max_period_limit must be an integer in \[1, 100000\]"),
    (dict(tolerance=0.02, max_iterations=0), r"max_iterations must be an integer in \[1, 10000000\]"),
    (dict(tolerance=0.02, coverage_surface_distance=2.0), r"coverage_surface_distance must be an angle in radians in \(0, pi/2\)"),
    (dict(tolerance=0.02, coverage_pixels=1), r"coverage_pixels must be an integer in \[2, 20000\]"),
    (dict(tolerance=0.02, min_area_limit=1.0), r"min_area_limit must be a number in \[0.0, 0.001\]"),
])
def test_converged_bad_input_names_the_parameter(kw, msg):
    with pytest.raises(ValueError, match=msg):
        atlas([40], [57], max_period=2, min_area=1e-3, **kw)


def test_converged_caps_are_estimated_and_refused():
    with pytest.raises(ValueError, match="pass confirm=True"):
        atlas([40], [57], max_period=2, min_area=1e-3, tolerance=0.02, max_period_limit=2000)
    e = A_MOD.estimate_resources(0, 0, 0, None, n_converged=2, converged=A_MOD._check_converged(
        0.02, 40, 1e-4, None, 100000, 1e-3, 400))
    from pwi_geom import converged_cost

    assert math.isclose(e["seconds"], 2 * converged_cost(40, 1e-4, 1e-4, 400, 100000)[0])


def test_cli_atlas_tolerance(capsys):
    args = ["atlas", "--theta-z", "40", "--theta-x", "65", "--max-period", "3", "--min-area", "1e-3",
            "--tolerance", "0.05", "--max-period-limit", "12", "--max-iterations", "800", "--coverage-pixels", "40",
            "--no-progress"]
    assert main(args + ["--json"]) == 0
    c = json.loads(capsys.readouterr().out)["protocols"][0]["converged"]
    r = _direct(40, 65)
    assert c["coverage_upper"] == r["coverage_upper"] and c["sampled_coverage"] == r["sampled_coverage"]
    assert main(args) == 0
    assert "converged coverage: " in capsys.readouterr().out
    assert main(["atlas", "--theta-z", "40", "--theta-x", "65", "--max-iterations", "10"]) == 2
    assert "--max-iterations sets the converged coverage" in capsys.readouterr().err


def test_atlas_figure_shows_the_converged_bound_and_gap(tmp_path):
    """With the converged quantities the figure gains their two maps, which
    show the stored values (the P <= 20 bound stays beside them)."""
    from tumbler.atlas.plotting import figure_atlas

    ds = atlas([40, 65], [40, 65], [90], max_period=3, min_area=1e-3, **CONV)
    fig = figure_atlas(ds, tmp_path / "a.png")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert any(t.startswith("converged run: certified") for t in titles)
    gap_ax = next(ax for ax in fig.axes if ax.get_title().startswith("converged run: gap"))
    shown = gap_ax.get_images()[0].get_array()
    assert np.allclose(np.asarray(shown).T, ds["coverage_gap"].values[:, :, 0])
    assert (tmp_path / "a.png").stat().st_size > 0
    plain = figure_atlas(atlas([40], [40], [90], max_period=3, min_area=1e-3))
    assert not any(ax.get_title().startswith("converged") for ax in plain.axes)
