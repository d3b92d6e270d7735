"""The layering of the project, checked with import-linter and an AST scan.

* The contracts are declared in ``pyproject.toml`` (``[tool.importlinter]``),
  so ``lint-imports`` in the project folder checks them as import-linter users
  expect; the tests here run it.
* ``layers``: ``tumbler`` > ``diffusion`` > ``flowing_layer`` > ``pwi_geom``;
  a package imports only the packages below it (``pwi_geom`` importing
  ``flowing_layer`` fails here).
* no package imports a private module (a name starting with ``_``) of
  another package: the expected contracts are generated from the private
  modules that exist and compared with ``pyproject.toml``, so a new private
  module fails here until the pyproject lists it (the message says what to
  write).
* no package takes a private *name* of another package (``from pwi_geom.cells
  import _helper``, ``pwi_geom.cells._helper``): import-linter sees modules,
  not names, so an AST scan checks this.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

PACKAGES = ["tumbler", "diffusion", "flowing_layer", "pwi_geom"]  # top to bottom
ROOT = Path(__file__).resolve().parents[1]


def _private_modules(pkg: str) -> list[str]:
    mod = importlib.import_module(pkg)
    out = []
    for info in pkgutil.walk_packages(mod.__path__, prefix=f"{pkg}."):
        if any(part.startswith("_") and part != "__main__" for part in info.name.split(".")[1:]):
            out.append(info.name)
    return sorted(out)


def _expected_contracts() -> list[dict]:
    """The contracts ``pyproject.toml`` must declare, from the packages and their private modules."""
    out = [{"id": "layers", "name": " > ".join(PACKAGES), "type": "layers", "layers": PACKAGES}]
    for pkg in sorted(PACKAGES):
        private = _private_modules(pkg)
        if private:
            out.append({"id": f"private-{pkg}", "name": f"no other package imports a private module of {pkg}",
                        "type": "forbidden", "source_modules": [p for p in PACKAGES if p != pkg],
                        "forbidden_modules": private, "allow_indirect_imports": True})
    return out


def _toml(contracts: list[dict]) -> str:
    """The contracts as TOML, to paste into ``pyproject.toml``."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return f'"{v}"'

    blocks = ["[[tool.importlinter.contracts]]\n" + "\n".join(f"{k} = {value(v)}" for k, v in c.items())
              for c in contracts]
    return "\n\n".join(blocks)


def _declared() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]


def _lint(cwd, extra_path=None):
    """``lint-imports`` with the contracts of ``pyproject.toml`` (packages found on ``extra_path`` first)."""
    env_path = [str(extra_path)] if extra_path else []
    code = ("import sys; sys.path[:0] = %r; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename=%r, no_cache=True))" % (env_path, str(ROOT / "pyproject.toml")))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd)


# -- private names ------------------------------------------------------------
def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_names_taken(pkg: str, source: str, filename: str = "<source>") -> list[str]:
    """Where ``source`` (a module of ``pkg``) takes a private name of another
    package: ``from X import _name`` or an attribute ``_name`` read through a
    name bound to a module or object of another package (``import X as m;
    m._name``, ``from X import cells; cells._name``)."""
    tree = ast.parse(source, filename)
    out, bound = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                if top in PACKAGES and top != pkg:
                    if any(_is_private(part) for part in a.name.split(".")[1:]):
                        out.append(f"{filename}:{node.lineno}: import {a.name}")
                    bound.add(a.asname or top)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            top = node.module.split(".")[0]
            if top in PACKAGES and top != pkg:
                for a in node.names:
                    if _is_private(a.name):
                        out.append(f"{filename}:{node.lineno}: from {node.module} import {a.name}")
                    bound.add(a.asname or a.name)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _is_private(node.attr):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in bound:
                out.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_private_modules_are_found():
    # the generated contracts cover real modules (else they would pass vacuously)
    assert "pwi_geom._kernels" in _private_modules("pwi_geom")
    assert "flowing_layer._kernels" in _private_modules("flowing_layer")


def test_pyproject_declares_the_generated_contracts():
    cfg = _declared()
    assert cfg["root_packages"] == PACKAGES
    assert cfg["include_external_packages"] is False
    expected = _expected_contracts()
    assert cfg["contracts"] == expected, (
        "the import-linter contracts of pyproject.toml are not those of the packages and private modules "
        "there are; write these in [tool.importlinter]:\n\n" + _toml(expected))


def test_contracts_hold():
    r = _lint(ROOT)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "Contracts: " in r.stdout and " broken" in r.stdout and "0 broken" in r.stdout
    assert f"{len(_expected_contracts())} kept" in r.stdout


def test_no_package_takes_a_private_name_of_another():
    found = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            found += private_names_taken(pkg, path.read_text(encoding="utf-8"), str(path.relative_to(ROOT)))
    assert not found, "private names of another package:\n" + "\n".join(found)


@pytest.mark.parametrize("pkg, source, n", [
    ("tumbler", "from pwi_geom.cells import _primitive_period\n", 1),
    ("tumbler", "import pwi_geom.cells as pc\npc._primitive_period(3)\n", 1),
    ("diffusion", "from flowing_layer import model\nmodel._coefficients(0.1, 0)\n", 1),
    ("diffusion", "import flowing_layer._kernels\n", 1),
    ("tumbler", "def f():\n    import pwi_geom\n    return pwi_geom.field._Precision\n", 1),
    ("pwi_geom", "from .field import _Precision\n", 0),                    # its own private name
    ("tumbler", "from pwi_geom import check_int as _check_int\n", 0),      # a public name, renamed
    ("tumbler", "from pwi_geom import Protocol\nProtocol(57, 57).__class__\n", 0),
])
def test_private_name_scan_finds_them(pkg, source, n):
    assert len(private_names_taken(pkg, source)) == n


@pytest.mark.parametrize("pkg, line", [
    ("pwi_geom", "import flowing_layer\n"),                 # an upward import
    ("flowing_layer", "from pwi_geom import _kernels\n"),   # a private module of another package
])
def test_contracts_fail_on_a_violation(tmp_path, pkg, line):
    # a copy of the packages with one bad import added must break a contract
    import shutil

    src = tmp_path / "src"
    for p in PACKAGES:
        shutil.copytree(ROOT / p, src / p, ignore=shutil.ignore_patterns("__pycache__"))
    (src / pkg / "_violation.py").write_text(line)
    r = _lint(tmp_path, extra_path=src)
    assert r.returncode != 0, r.stdout[-3000:]
    assert "BROKEN" in r.stdout
