"""The documentation builds without warnings (sphinx-build -W), as in CI."""

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

_missing = [m for m in ("sphinx", "numpydoc") if importlib.util.find_spec(m) is None]
pytestmark = pytest.mark.skipif(bool(_missing), reason=f"docs build needs {', '.join(_missing)} "
                                "(pip install '.[docs]')")


def _build(src: Path, out: Path):
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "-E",
           "-d", str(out / ".doctrees"), str(src), str(out / "html")]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=str(ROOT), timeout=300)


def test_docs_build_without_warnings(tmp_path):
    r = _build(DOCS, tmp_path)
    assert r.returncode == 0, f"sphinx-build -W failed:\n{r.stderr[-4000:]}"
    html = tmp_path / "html"
    for page in ("index", "getting_started", "reproduce", "exactness", "api", "benchmarks",
                 "models/conventions", "models/pwi", "models/flowing_layer", "models/diffusion",
                 "examples/cells_symbolic", "examples/poincare_section",
                 "examples/eps_continuation", "examples/residence_dask",
                 "examples/experimental_track"):
        assert (html / f"{page}.html").exists(), page
    api = (html / "api.html").read_text(encoding="utf-8")
    # the API reference is generated from the code, not written by hand
    for name in ("find_cells", "exceptional_set", "fl_map", "run_study", "read_track", "reproduce"):
        assert name in api, name


def test_package_notes_are_included(tmp_path):
    """docs/flowing_layer.md and docs/diffusion.md (owned by the package
    authors) are shown on the model pages, and a missing one is no warning."""
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build"))
    (src / "flowing_layer.md").write_text("# FL notes\n\nMarker-text-fl-1234 with `code`.\n")
    if (src / "diffusion.md").exists():
        (src / "diffusion.md").unlink()
    r = _build(src, tmp_path / "out")
    assert r.returncode == 0, r.stderr[-4000:]
    fl = (tmp_path / "out" / "html" / "models" / "flowing_layer.html").read_text(encoding="utf-8")
    assert "Marker-text-fl-1234" in fl
    d = (tmp_path / "out" / "html" / "models" / "diffusion.html").read_text(encoding="utf-8")
    assert "not written yet" in d


def test_optional_automodule_lists_a_module_only_when_it_exists(tmp_path):
    """``.. optional-automodule::`` (docs/_ext/tumbler_docs.py) documents an
    importable module under its title and leaves out a missing one without a
    warning, so the API page needs no edit when a module of the application
    is merged."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        "extensions = ['sphinx.ext.autodoc', 'tumbler_docs']\n"
        "exclude_patterns = ['_build']\n")
    (src / "index.rst").write_text(
        "Test\n====\n\n"
        ".. optional-automodule:: json\n   :title: Present-module-title-5678\n\n"
        ".. optional-automodule:: no_such_module_of_tumbler_0000\n   :title: Missing-module-title-9012\n")
    r = _build(src, tmp_path / "out")
    assert r.returncode == 0, r.stderr[-4000:]
    html = (tmp_path / "out" / "html" / "index.html").read_text(encoding="utf-8")
    assert "Present-module-title-5678" in html
    assert "dumps" in html  # the module's members are documented
    assert "Missing-module-title-9012" not in html
