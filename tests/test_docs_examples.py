"""Every worked example of the documentation runs (doctest of the .rst pages)."""

import doctest
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAGES = sorted(p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.rst")
               if "_build" not in p.parts and ">>>" in p.read_text(encoding="utf-8"))


def test_examples_exist():
    for name in ("cells_symbolic", "poincare_section", "eps_continuation", "residence_dask",
                 "experimental_track"):
        assert f"examples/{name}.rst" in PAGES, name
    assert "getting_started.rst" in PAGES


@pytest.mark.parametrize("page", PAGES)
def test_page_examples_run(page, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    if page == "examples/residence_dask.rst":
        pytest.importorskip("distributed")
    monkeypatch.chdir(tmp_path)  # examples may write files
    res = doctest.testfile(str(DOCS / page), module_relative=False, report=True,
                           optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
                           verbose=False)
    assert res.attempted > 0
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples failed in {page}"


def test_flowing_layer_api_at_a_glance_runs(tmp_path, monkeypatch):
    """The code block of docs/flowing_layer.md section 1 runs as written."""
    import pathlib

    text = (pathlib.Path(__file__).parent.parent / "docs" / "flowing_layer.md").read_text()
    start = text.index("```python", text.index("## 1. API at a glance")) + len("```python")
    code = text[start:text.index("```", start)]
    monkeypatch.chdir(tmp_path)  # it writes s.npz
    exec(compile(code, "docs/flowing_layer.md", "exec"), {})
    assert (tmp_path / "s.npz").exists()
