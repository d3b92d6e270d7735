"""The layering of the project, checked with import-linter.

* ``layers``: ``tumbler`` > ``diffusion`` > ``flowing_layer`` > ``pwi_geom``;
  a package imports only the packages below it (``pwi_geom`` importing
  ``flowing_layer`` fails here).
* no package imports a private module (a name starting with ``_``) of
  another package: the contracts are generated from the private modules that
  exist, so a new private module is covered without editing this file.
"""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys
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


def _config() -> str:
    def block(key, values):
        return [f"{key} ="] + [f"    {v}" for v in values]

    lines = ["[importlinter]", *block("root_packages", PACKAGES), "include_external_packages = False", "",
             "[importlinter:contract:layers]", "name = tumbler > diffusion > flowing_layer > pwi_geom",
             "type = layers", *block("layers", PACKAGES), ""]
    for pkg in PACKAGES:
        private = _private_modules(pkg)
        if not private:
            continue
        lines += [f"[importlinter:contract:private-{pkg}]",
                  f"name = no other package imports a private module of {pkg}", "type = forbidden",
                  *block("source_modules", [p for p in PACKAGES if p != pkg]),
                  *block("forbidden_modules", private), "allow_indirect_imports = True", ""]
    return "\n".join(lines)


def _lint(tmp_path, extra_path=None):
    cfg = tmp_path / "importlinter.ini"
    cfg.write_text(_config())
    env_path = [str(extra_path)] if extra_path else []
    code = ("import sys; sys.path[:0] = %r; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename=%r, no_cache=True))" % (env_path, str(cfg)))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)


def test_private_modules_are_found():
    # the generated contracts cover real modules (else they would pass vacuously)
    assert "pwi_geom._kernels" in _private_modules("pwi_geom")
    assert "flowing_layer._kernels" in _private_modules("flowing_layer")


def test_contracts_hold(tmp_path):
    r = _lint(tmp_path)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "Contracts: " in r.stdout and " broken" in r.stdout and "0 broken" in r.stdout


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
