"""The shipped files are self-contained: no reference to project-internal
files that users do not have (the developers' model notes and the paper's
source).  The paper is cited by its reference, Zaman et al., Nat. Commun. 9,
3122 (2018)."""

import re
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
#: What ships: the four packages, the documentation, the README and the build file.
SHIPPED = ["pwi_geom", "flowing_layer", "diffusion", "tumbler", "docs", "README.md", "pyproject.toml"]
#: Files already self-contained (kept so by the strict test below).
CLEAN_DOCS = ["docs/index.rst", "docs/getting_started.rst", "docs/exactness.rst", "docs/api.rst",
              "docs/benchmarks.rst", "docs/models/conventions.rst", "docs/models/pwi.rst",
              "docs/conf.py", "docs/_ext", "docs/examples/cells_symbolic.rst",
              "docs/examples/poincare_section.rst", "docs/examples/eps_continuation.rst", "README.md"]
# the team's spec and the paper's source file, which are not shipped (names built so this file does not cite them)
_SPEC, _SOURCE = "MODEL" + ".md", "seed-" + "paper.tex"
FORBIDDEN = re.compile(re.escape(_SPEC) + r"|seed[-_ ]paper(\.tex)?", re.IGNORECASE)
SUFFIXES = {".py", ".rst", ".md", ".txt", ".toml", ".cfg", ".ini", ".json", ".html", ".css", ".js"}


def _files(entries, root):
    for e in entries:
        p = root / e
        if p.is_file():
            yield p
        elif p.is_dir():
            for f in sorted(p.rglob("*")):
                if (f.is_file() and f.suffix in SUFFIXES and "_build" not in f.parts
                        and "__pycache__" not in f.parts):
                    yield f


def _mentions(entries, root=ROOT):
    out = []
    for f in _files(entries, root):
        for k, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if FORBIDDEN.search(line):
                out.append(f"{f.relative_to(root)}:{k}: {line.strip()[:100]}")
    return out


def test_the_scan_finds_a_mention(tmp_path):
    """The check can fail: files that name the model notes or the paper's source are reported."""
    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    (tmp_path / "pkg" / "sub" / "m.py").write_text(f'"""See {_SPEC}, section 2."""\n')
    (tmp_path / "pkg" / "ok.py").write_text('"""Zaman et al., Nat. Commun. 9, 3122 (2018)."""\n')
    (tmp_path / "README.md").write_text(f"Intro.\nFrom {_SOURCE}.\n")
    found = _mentions(["pkg", "README.md"], tmp_path)
    assert sorted(found) == [f"README.md:2: From {_SOURCE}.",
                             f"pkg/sub/m.py:1: \"\"\"See {_SPEC}, section 2.\"\"\""], found


def test_documentation_pages_are_self_contained():
    found = _mentions(CLEAN_DOCS)
    assert not found, "shipped docs mention files users do not have:\n" + "\n".join(found)


def test_shipped_files_are_self_contained():
    found = _mentions(SHIPPED)
    assert not found, "shipped files mention files users do not have:\n" + "\n".join(found)
