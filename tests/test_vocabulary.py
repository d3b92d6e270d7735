"""One name per quantity: the public signatures of every package use the
names of ``pwi_geom.VOCABULARY``, never a rejected synonym; the renamed names
still work, with a DeprecationWarning that names the new one."""

import importlib
import inspect
import warnings

import numpy as np
import pytest

from pwi_geom import PENDING_RENAMES, RENAMES, VOCABULARY, Protocol, rejected_names

PACKAGES = ("pwi_geom", "flowing_layer", "diffusion", "tumbler.atlas")

#: parameters whose name is a rejected synonym for another quantity, with the reason
ALLOWED = {
    ("pwi_geom", "side", "n"): "the predicate's normal vector (side(n, p)), kept short in the hot path",
    ("diffusion", "Runner.advance", "n"): "units of progress, not iterations",
    ("diffusion", "format_bytes", "n"): "a number of bytes",
    ("diffusion", "DiscRegion.__init__", "angular_radius"): "the deprecated keyword itself (one release)",
}


def _public_callables():
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isclass(obj):
                for k, v in vars(obj).items():
                    if inspect.isfunction(v) and (not k.startswith("_") or k == "__init__"):
                        yield pkg, f"{name}.{k}", v
                if "__init__" not in vars(obj) and hasattr(obj, "__dataclass_fields__"):
                    yield pkg, f"{name}.__init__", obj
            elif inspect.isfunction(obj):
                yield pkg, name, obj


def test_no_public_parameter_uses_a_rejected_name():
    bad = rejected_names()
    found = []
    for pkg, name, f in _public_callables():
        try:
            params = inspect.signature(f).parameters
        except (TypeError, ValueError):
            continue
        for p in params:
            if p in bad and (pkg, name, p) not in ALLOWED:
                found.append(f"{pkg}.{name}({p}): use {bad[p]!r}")
    assert not found, "\n".join(found)


RESULT_CLASSES = [("pwi_geom", "Cell"), ("flowing_layer", "Island"), ("diffusion", "DiscRegion"),
                  ("diffusion", "Track")]

#: attributes of the result classes under a rejected name that are not (yet) deprecated, with the reason
ALLOWED_ATTRIBUTES = {
    ("diffusion", "Track", "n_iter"): "the number of iterations; its new name 'iterations' is the deprecated "
                                      "alias of the array Track.iteration in 0.2, so n_iter is deprecated only "
                                      "in the next release (CHANGELOG: the two-step rename of Track.iterations)",
}


@pytest.mark.parametrize("pkg, cls", RESULT_CLASSES)
def test_result_objects_name_their_floats_with_units(pkg, cls):
    """The fields of the result objects: no rejected name except as a deprecated alias."""
    C = getattr(importlib.import_module(pkg), cls)
    bad = rejected_names()
    fields = getattr(C, "__dataclass_fields__", {})
    assert not [f for f in fields if f in bad and fields[f]._field_type is not getattr(
        __import__("dataclasses"), "_FIELD_INITVAR")]
    for k, v in vars(C).items():
        if k in bad and (pkg, cls, k) not in ALLOWED_ATTRIBUTES:
            assert isinstance(v, property) and getattr(v.fget, "__deprecated_alias__", None), (cls, k)


def test_the_table_is_consistent():
    names = [row["name"] for row in VOCABULARY]
    assert len(names) == len(set(names))
    rej = rejected_names()
    assert not set(rej) & set(names) - {"n"}, "a name is also rejected"
    for where, old, new in RENAMES + PENDING_RENAMES:
        assert old != new and where


def test_changelog_lists_every_rename():
    import pathlib

    text = (pathlib.Path(__file__).resolve().parents[1] / "CHANGELOG.md").read_text()
    for where, old, new in RENAMES + PENDING_RENAMES:
        for name in (old + ", " + new).split(", "):
            assert f"`{name.strip()}`" in text, (where, name)


# -- the old names keep working, with a warning naming the new one -----------------------------
def _warns_new(name):
    return pytest.warns(DeprecationWarning, match=f"use '{name}'")


def test_old_names_still_work():
    from diffusion import DiscRegion, region_diameter_rad, region_size
    from pwi_geom import exceptional_set, find_cells, forward

    p = Protocol(57, 57)
    x = np.array([[0.3, -0.9, 0.3]]) / np.linalg.norm([0.3, -0.9, 0.3])
    with _warns_new("iterations"):
        old = forward(x, p, n=3)
    assert np.array_equal(old, forward(x, p, iterations=3))
    with _warns_new("iterations"):
        assert len(exceptional_set(p, n_iter=2)["blue"]) == len(exceptional_set(p, 2)["blue"])
    c = find_cells(Protocol(90, 90), max_period=2)[0]
    with _warns_new("area_sr"):
        assert c.area_float == c.area_sr
    with _warns_new("area_interval_sr"):
        assert c.area_interval == c.area_interval_sr
    with pytest.warns(DeprecationWarning, match=r"area_float\(\) is deprecated, use the property 'area_sr'"):
        assert c.polygon.area_float() == c.polygon.area_sr
    with _warns_new("radius_rad"):
        d = DiscRegion([0, -1, 0], angular_radius=0.2)
    assert d.radius_rad == 0.2
    with _warns_new("radius_rad"):
        assert d.angular_radius == 0.2
    with _warns_new("region_diameter_rad"):
        assert region_size(d) == region_diameter_rad(d)
    with pytest.raises(TypeError, match="got both 'n' \\(deprecated\\) and 'iterations'"):
        forward(x, p, 2, n=2) if False else forward(x, p, n=2, iterations=2)


def test_new_names_warn_nothing():
    from pwi_geom import find_cells, forward

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = find_cells(Protocol(90, 90), max_period=2)[0]
        c.area_sr, c.area_interval_sr, c.to_dict()
        forward(np.array([[0.0, -1.0, 0.0]]), Protocol(57, 57), iterations=2)


def test_the_conventions_page_has_the_table():
    import pathlib

    text = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "models" / "conventions.rst").read_text()
    assert "Vocabulary" in text
    for row in VOCABULARY:
        assert f"``{row['name']}``" in text and row["quantity"] in text, row["name"]


def test_island_area_error_old_name():
    import io

    from diffusion import read_track
    from flowing_layer import Island

    isl = Island(1, 0, 0, np.array([0.0, -0.9, 0.0]), "elliptic", 0.1, area_sr=0.5, area_error_sr=0.01)
    with _warns_new("area_error_sr"):
        assert isl.area_error == isl.area_error_sr == 0.01
    assert isl.to_dict()["area_error_sr"] == 0.01


def test_track_iterations_two_step_rename():
    """0.2: Track.iteration is the array and Track.iterations its deprecated alias
    (the array still, with a warning); the count is Track.n_iter, without one.
    The next release: Track.iterations the count, Track.n_iter its alias."""
    import io

    from diffusion import Track, read_track

    tr = read_track(io.StringIO("iteration,x,z\n3,0,0\n4,10,5\n5,0,0\n"), units="mm")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert tr.iteration.tolist() == [3, 4, 5]
        assert tr.n_iter == len(tr.iteration) - 1 == 2
    with pytest.warns(DeprecationWarning, match=r"Track\.iterations \(the array of iteration numbers\) is renamed "
                      r"Track\.iteration; in the next release Track\.iterations will be the number of iterations, "
                      r"today Track\.n_iter"):
        old = tr.iterations
    assert isinstance(old, np.ndarray) and np.array_equal(old, tr.iteration)
    # the constructor's old keyword for the array
    pos = np.array([[0.0, -1.0, 0.0]] * 2)
    with _warns_new("iteration"):
        t2 = Track(iterations=np.array([0, 1]), positions=pos, view="3d", source="s")
    assert t2.iteration.tolist() == [0, 1] and t2.n_iter == 1
    assert "iterations" not in inspect.signature(Track).parameters
    with pytest.raises(TypeError, match="got both 'iterations' \\(deprecated\\) and 'iteration'"):
        Track(np.array([0, 1]), pos, "3d", "s", iterations=np.array([0, 1]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Track(iteration=np.array([0, 1]), positions=pos, view="3d", source="s").n_iter == 1
