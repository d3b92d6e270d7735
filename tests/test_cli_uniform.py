"""One command line: the same protocol parser, flags, seed rule, radius option
and one-line errors in every subcommand; angles as the user wrote them; flags
spelt as the library's parameters (old spellings hidden, with a note)."""

import json
import subprocess
import sys
from decimal import Decimal
from fractions import Fraction

import pytest

import diffusion
from pwi_geom import CellSearch, Protocol, find_cells, parse_degrees
from tumbler.cli import build_parser, main

MINE = ("cells", "pwi", "section", "islands", "residence", "track")


def _subparsers():
    return build_parser()._subparsers._group_actions[0].choices


def _options(name):
    return {s for a in _subparsers()[name]._actions for s in a.option_strings}


class _Reached(Exception):
    """Raised by a stand-in for the computation: the command got past its checks."""


def _stand_in(monkeypatch, module, name, seen=None):
    def run(*args, **kw):
        if seen is not None:
            seen.update(kw, args=args)
        raise _Reached(name)

    monkeypatch.setattr(module, name, run)


# -- angles -------------------------------------------------------------------
@pytest.mark.parametrize("given, reduced", [("-57", "123"), ("1e6", "100"),
                                            ("-115/2", "245/2"), ("237", "57")])
def test_reduced_angles_are_announced_and_named(given, reduced, capsys):
    assert main(["cells", given, "57", "--max-period", "2", "--json"]) == 0
    cap = capsys.readouterr()
    note = [line for line in cap.err.splitlines() if "note" in line]
    assert len(note) == 1 and f"theta_z {given} reduced modulo 180 to {reduced}" in note[0]
    assert json.loads(cap.out)["protocol"]["theta_z"] == reduced  # the protocol actually computed


def test_angles_in_range_give_no_note(capsys):
    assert main(["cells", "57", "57", "--max-period", "1"]) == 0
    assert "note" not in capsys.readouterr().err


@pytest.mark.parametrize("angle", ["-inf", "-nan", "-Infinity"])
def test_negative_non_finite_angles_are_values_not_options(angle, capsys):
    assert main(["cells", angle, "57"]) == 2
    err = capsys.readouterr().err.strip()
    assert "theta_z" in err and "finite" in err and "\n" not in err


def test_fractions_print_as_written(capsys):
    assert main(["cells", "57.5", "57", "--max-period", "1"]) == 0
    assert capsys.readouterr().out.startswith("Protocol(57.5, 57):")
    assert main(["cells", "115/2", "57", "--max-period", "1"]) == 0
    assert capsys.readouterr().out.startswith("Protocol(115/2, 57):")


def test_decimal_angles():
    assert Protocol(Decimal("57.5"), 57).theta_z == Fraction(115, 2)
    assert parse_degrees(Decimal("-0.25")) == Fraction(-1, 4)
    with pytest.raises(ValueError, match="theta_x must be a finite number"):
        Protocol(57, Decimal("Infinity"))


@pytest.mark.parametrize("bad", ["57,57", None, 57, (57, 57)])
def test_find_cells_names_protocol(bad):
    with pytest.raises(TypeError, match="protocol must be a pwi_geom.Protocol"):
        find_cells(bad, max_period=1)
    with pytest.raises(TypeError, match="protocol"):
        CellSearch(bad)


# -- one-line errors, no usage dump -------------------------------------------
@pytest.mark.parametrize("argv, needle", [
    (["cells", "57"], "THETA_X"),
    (["cells", "57", "57", "--sense", "bogus"], "--sense"),
    (["cells", "57", "57", "--no-such-option"], "--no-such-option"),
    (["residence", "57", "57", "--eps", "0", "--tracers", "1e12"], "--tracers"),
    (["residence", "57", "57", "--eps", "0", "--tracers", "ten"], "--tracers"),
    (["residence", "57", "57", "--eps", "x"], "--eps"),
    (["residence", "57", "57", "--eps", "0", "--seed", "-1"], "--seed"),
    (["residence", "57", "57", "--eps", "0", "--max-period", "1.5"], "--max-period"),
    (["section", "57", "57", "--eps", "0.1", "--seed", "2.5"], "--seed"),
    (["track", "t.csv", "57", "57", "--eps", "0", "--compare", "-1"], "--compare"),
    (["track", "t.csv", "57", "57", "--eps", "0", "--radius-mm", "0"], "--radius-mm"),
    (["track", "t.csv", "nan", "57", "--eps", "0"], "theta_z"),
])
def test_errors_are_one_line_naming_the_option(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "usage" not in err, err
    assert "n_repeats" not in err


def test_integers_in_exponent_notation(monkeypatch):
    seen = {}
    _stand_in(monkeypatch, diffusion, "run_study", seen)
    with pytest.raises(_Reached):
        main(["residence", "57", "57", "--eps", "0", "--tracers", "1e3", "--iterations", "2e2", "--workers", "1"])
    assert seen["tracers"] == 1000 and seen["iterations"] == 200


# -- the same options everywhere --------------------------------------------------
@pytest.mark.parametrize("name", MINE)
def test_every_subcommand_has_the_shared_options(name):
    opts = _options(name)
    assert {"--axis-angle", "--sense", "--progress", "--no-progress"} <= opts
    sub = _subparsers()[name]
    assert "MODEL" + ".md" not in sub.format_help()  # the team's spec file, not shipped
    pos = [a.dest for a in sub._actions if not a.option_strings]
    assert pos[-2:] == ["theta_z", "theta_x"]


@pytest.mark.parametrize("name", ["section", "islands", "residence", "track"])
def test_model_options_and_radius(name):
    opts = _options(name)
    assert {"--eps", "--interface", "--radius"} <= opts
    help_text = _subparsers()[name].format_help()
    assert "--radius R" in help_text and "--shell" not in help_text  # the old spelling is hidden


@pytest.mark.parametrize("name", ["pwi", "section", "residence", "track"])
def test_seed_rule(name):
    sub = _subparsers()[name]
    (seed,) = [a for a in sub._actions if "--seed" in a.option_strings]
    assert seed.default == "0" and "0 <= S < 2^63" in seed.help


@pytest.mark.parametrize("name", ["section", "islands", "residence", "track"])
def test_shell_is_a_deprecated_alias_of_radius(name, capsys):
    argv = ([name] if name != "track" else [name, "t.csv"]) + ["57", "57", "--eps", "0.1"]
    new = build_parser().parse_args(argv + ["--radius", "0.8"])
    assert new.radius == "0.8" and "deprecated" not in capsys.readouterr().err
    old = build_parser().parse_args(argv + ["--shell", "0.8"])
    assert "note: --shell is deprecated, use --radius" in capsys.readouterr().err
    assert vars(old) == vars(new)  # the same arguments, so the same result
    assert build_parser().parse_args(argv).radius == "0.9"  # the alias does not touch the default


def test_residence_passes_interface_seed_radius_and_progress(monkeypatch):
    seen = {}
    _stand_in(monkeypatch, diffusion, "run_study", seen)
    with pytest.raises(_Reached):
        main(["residence", "57", "57", "--eps", "0.1", "--interface", "balanced", "--radius", "0.8",
              "--seed", "7", "--workers", "1", "--progress"])
    assert seen["interface"] == "balanced" and seen["radius"] == 0.8 and seen["seed"] == 7
    assert seen["progress"] is True and seen["workers"] == 1
    with pytest.raises(_Reached):
        main(["residence", "57", "57", "--eps", "0", "--no-progress", "--workers", "1"])
    assert seen["progress"] is False and seen["seed"] == 0 and seen["interface"] == "paper"


def test_pwi_points_takes_the_seed(monkeypatch, tmp_path):
    import pwi_geom

    seen = {}
    _stand_in(monkeypatch, pwi_geom, "exceptional_points", seen)
    with pytest.raises(_Reached):
        main(["pwi", "45", "45", "--method", "points", "--iterations", "5", "--seeds", "10", "--seed", "3",
              "--plot", str(tmp_path / "p.png")])
    assert seen["seed"] == 3


def test_help_does_not_import_the_models():
    code = ("import sys; from tumbler.cli import build_parser; build_parser().format_help(); "
            "print(sorted(m for m in ('numpy', 'numba', 'flint', 'matplotlib', 'scipy') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"


# -- one set of conventions for the shared options, in every subcommand ------------
from tumbler.cli import args as cli_args  # noqa: E402

ALL = tuple(sorted(_subparsers()))
#: subcommands whose runs can be long: a time estimate refused without --yes
LONG_RUNS = ("atlas", "cells", "coverage", "islands", "periodic", "pwi", "residence", "section", "track")


def _action(name, option):
    sub = _subparsers()[name]
    sub.format_help()  # fills in the help read from the library (atlas)
    found = [a for a in sub._actions if option in a.option_strings]
    return found[0] if found else None


def test_the_subcommands_are_all_checked():
    assert set(ALL) == {"atlas", "cells", "coverage", "explore", "islands", "periodic", "pwi", "reproduce", "residence",
                        "section", "track"}


@pytest.mark.parametrize("name", ALL)
def test_workers_option(name):
    a = _action(name, "--workers")
    if a is None:
        return
    assert a.default is None and a.help.endswith(cli_args.WORKERS_RULE), a.help  # all usable CPUs
    assert a.metavar == "N"


@pytest.mark.parametrize("name", ALL)
def test_seed_option(name):
    a = _action(name, "--seed")
    if a is None:
        return
    assert a.default == "0" and a.help.startswith(cli_args.SEED_RULE)
    # the seed's independence of --workers is said only where there is --workers
    assert ("--workers" in a.help) == (_action(name, "--workers") is not None), a.help


@pytest.mark.parametrize("name", ALL)
def test_progress_option(name):
    a = _action(name, "--progress")
    if name == "explore":  # a server: no progress bar
        assert a is None
        return
    assert a is not None and "--no-progress" in a.option_strings
    assert a.default is None and a.help == cli_args.PROGRESS_RULE  # on when stderr is a terminal


@pytest.mark.parametrize("name", ALL)
def test_yes_option(name):
    a = _action(name, "--yes")
    assert (a is not None) == (name in LONG_RUNS), name
    if a is not None:
        assert a.help.startswith(cli_args.YES_RULE) and a.default is False


@pytest.mark.parametrize("name", ALL)
def test_json_plot_and_out_options(name):
    j = _action(name, "--json")
    if j is not None:
        assert j.help.startswith(cli_args.JSON_RULE) and j.default is False
    p = _action(name, "--plot")
    if p is not None:
        assert p.metavar == "FILE" and p.help.startswith("write a figure: ") and ".svg" in p.help
    o = _action(name, "--out")
    if o is not None:
        assert "-o" in o.option_strings


@pytest.mark.parametrize("name", ALL)
def test_short_options_are_the_same_everywhere(name):
    for a in _subparsers()[name]._actions:
        longs = [s for s in a.option_strings if s.startswith("--")]
        shorts = [s for s in a.option_strings if not s.startswith("--")]
        if "-h" in shorts:
            continue
        expected = [cli_args.SHORT_OPTIONS[s] for s in longs if s in cli_args.SHORT_OPTIONS]
        assert shorts == expected, (name, a.option_strings)


def test_atlas_takes_its_defaults_and_ranges_from_the_library():
    import inspect

    from tumbler.atlas import INT_RANGES, atlas

    sig = inspect.signature(atlas).parameters
    text = _subparsers()["atlas"].format_help()
    assert "{default}" not in text and "{lo}" not in text and "{max_points}" not in text
    for opt, param in [("--max-period", "max_period"), ("--phi-iterations", "phi_iterations"),
                       ("--phi-pixels", "phi_pixels"), ("--block-size", "block_size")]:
        a = _action("atlas", opt)
        assert f"(default {sig[param].default})" in a.help and a.default is None
        lo, hi = INT_RANGES[param]
        assert f"[{lo}, {cli_args._fmt_bound(hi)}]" in a.help


def test_atlas_defaults_to_all_usable_cpus_and_the_library_defaults(monkeypatch):
    import importlib
    import inspect

    import tumbler.atlas
    from tumbler.cli import resources

    sig = inspect.signature(importlib.import_module("tumbler.atlas.atlas").atlas).parameters
    seen = {}
    _stand_in(monkeypatch, tumbler.atlas, "atlas", seen)
    with pytest.raises(_Reached):
        main(["atlas", "--theta-z", "57", "--theta-x", "57"])
    assert seen["workers"] == resources.usable_cpus()
    for p in ("max_period", "min_area", "phi_surface_distance", "phi_iterations", "phi_pixels", "block_size"):
        assert seen[p] == sig[p].default, p
    assert seen["names"]["confirm"] == "--yes" and seen["names"]["store"] == "--out"
    with pytest.raises(_Reached):
        main(["atlas", "--theta-z", "57", "--theta-x", "57", "-j", "1", "--max-period", "3"])
    assert seen["workers"] == 1 and seen["max_period"] == 3


def test_atlas_library_errors_name_the_options(tmp_path, capsys):
    # a run refused by the library speaks of the command's options
    base = ["atlas", "--theta-z", "57", "--theta-x", "57", "-j", "1", "--phi", "--phi-iterations", "1e7"]
    assert main(base + ["--phi-pixels", "2000"]) == 2  # about 4 days
    err = capsys.readouterr().err
    assert "would take" in err and "pass --yes" in err and "confirm" not in err
    assert main(base + ["--phi-pixels", "20000", "--yes"]) == 2  # tens of GB
    err = capsys.readouterr().err
    assert "fewer --phi-pixels or fewer --workers" in err and "phi_pixels" not in err


def test_cells_refuses_a_search_of_more_than_a_day(capsys):
    assert main(["cells", "57", "57", "--max-period", "100000"]) == 2
    err = capsys.readouterr().err.strip()
    assert "would take" in err and "--yes" in err and "\n" not in err


def test_negative_angles_rely_on_argparse_reading_its_matcher():
    # argparse has no public switch for values starting with "-"; the CLI sets its private
    # _negative_number_matcher in one place (tumbler.cli._Parser). If argparse renames or
    # stops reading it, this fails.
    import argparse
    import re

    plain = argparse.ArgumentParser()
    assert isinstance(getattr(plain, "_negative_number_matcher", None), re.Pattern)
    plain.add_argument("x")
    plain._negative_number_matcher = re.compile(r"^-\d+/\d+$")
    assert plain.parse_args(["-115/2"]).x == "-115/2"  # argparse uses the attribute
    args = build_parser().parse_args(["cells", "-115/2", "-acos(1/3)", "--max-period", "1"])
    assert (args.theta_z, args.theta_x) == ("-115/2", "-acos(1/3)")


# -- flags spelt as the library's parameters; old spellings hidden, with a note -------------------
def _visible(action):
    import argparse

    return action.help != argparse.SUPPRESS


@pytest.mark.parametrize("name", ALL)
def test_no_flag_spells_a_rejected_synonym(name):
    """A shown flag is never a rejected synonym of pwi_geom.VOCABULARY (``--shell``,
    ``--n-iter``, ``--phi-eps``); a hidden one is a deprecated alias of a shown flag."""
    from pwi_geom import rejected_names

    bad = rejected_names()
    sub = _subparsers()[name]
    sub.format_help()
    shown = {s: a for a in sub._actions if _visible(a) for s in a.option_strings}
    for a in sub._actions:
        for s in a.option_strings:
            ident = s.lstrip("-").replace("-", "_")
            if _visible(a):
                assert ident not in bad, f"tumbler {name} {s}: use --{bad[ident].replace('_', '-')}"
            else:
                assert isinstance(a, cli_args._DeprecatedAlias), (name, s)
                assert a.new in shown and shown[a.new].dest == a.dest, (name, s, a.new)


@pytest.mark.parametrize("name", ALL)
def test_eps_is_the_layer_thickness_wherever_it_is_shown(name):
    a = _action(name, "--eps")
    if a is not None and _visible(a):
        assert a.dest == "eps" and "thickness" in a.help, (name, a.help)


def test_atlas_flags_are_the_library_parameters():
    from tumbler.cli.atlas import PARAMETERS

    conventions = {"--out": "store", "--yes": "confirm", "--no-symmetry": "symmetry"}  # the shared CLI flags
    for opt, param in PARAMETERS.items():
        if opt not in conventions:
            assert opt == "--" + param.replace("_", "-"), (opt, param)
        assert _action("atlas", opt) is not None and _visible(_action("atlas", opt)), opt


@pytest.mark.parametrize("name, argv, new, old, param", [
    ("coverage", ["coverage", "57", "57"], "--surface-distance", "--eps", "surface_distance"),
    ("atlas", ["atlas", "--theta-z", "57", "--theta-x", "57", "--phi"], "--phi-surface-distance", "--phi-eps",
     "phi_surface_distance"),
])
def test_renamed_flags_reach_the_library(monkeypatch, capsys, name, argv, new, old, param):
    import pwi_geom
    import tumbler.atlas

    module, func = (pwi_geom, "converged_coverage") if name == "coverage" else (tumbler.atlas, "atlas")
    seen = {}
    _stand_in(monkeypatch, module, func, seen)
    with pytest.raises(_Reached):
        main(argv + [new, "0.02"])
    assert seen[param] == 0.02 and "deprecated" not in capsys.readouterr().err
    def same(kw):  # the progress callback is a new function each run
        return {k: v for k, v in kw.items() if not callable(v)}

    new_kw = same(seen)
    with pytest.raises(_Reached):
        main(argv + [old, "0.02"])
    assert f"tumbler {name}: note: {old} is deprecated, use {new}" in capsys.readouterr().err
    assert same(seen) == new_kw
    assert main(argv + [old, "2"]) == 2  # checked as the new flag, and named so
    assert f"{new} must be a number in (0.0, " in capsys.readouterr().err


def test_coverage_surface_distance_old_and_new_give_the_same_result(capsys):
    base = ["coverage", "45", "90", "--tolerance", "0.3", "--max-period-limit", "12", "--pixels", "40",
            "--max-iterations", "100", "--json", "--no-progress"]
    assert main(base + ["--surface-distance", "0.01"]) == 0
    cap = capsys.readouterr()
    new = json.loads(cap.out)
    assert new["surface_distance"] == 0.01 and "deprecated" not in cap.err
    assert main(base + ["--eps", "0.01"]) == 0
    cap = capsys.readouterr()
    old = json.loads(cap.out)
    assert "note: --eps is deprecated, use --surface-distance" in cap.err
    old.pop("seconds"), new.pop("seconds")  # the run time
    assert old == new


def test_atlas_phi_surface_distance_old_and_new_give_the_same_result(capsys):
    base = ["atlas", "--theta-z", "90", "--theta-x", "90", "--max-period", "2", "--min-area", "1e-3", "--phi",
            "--phi-iterations", "6", "--phi-pixels", "60", "-j", "1", "--json", "--no-progress"]
    assert main(base + ["--phi-surface-distance", "0.02"]) == 0
    cap = capsys.readouterr()
    new = json.loads(cap.out)
    assert new["phi_settings"]["surface_distance"] == 0.02 and "deprecated" not in cap.err
    assert main(base + ["--phi-eps", "0.02"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out) == new and "note: --phi-eps is deprecated, use --phi-surface-distance" in cap.err
