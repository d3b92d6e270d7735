"""The README's reproduce command end to end (slow: about a minute or two)."""

import json
import subprocess
import sys

import pytest

from tumbler import reproduce as R


@pytest.mark.slow
def test_quick_run_makes_every_panel(tmp_path):
    out = tmp_path / "paper-figures"
    p = subprocess.run([sys.executable, "-m", "tumbler.cli", "reproduce", "--quick", "--out", str(out),
                        "--no-progress"], capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-3000:]
    js = json.loads((out / "summary.json").read_text())
    assert set(js["panels"]) == set(R.PANELS)
    for name, r in js["panels"].items():
        assert r["status"] == "done", (name, r["status"])
        for f in r["files"]:
            assert (out / f).stat().st_size > 1000, f
    assert (out / "video1.gif").exists() and (out / "video2.gif").exists()
    assert not [c for c in js["claims"] if c["verdict"] == "CONTRADICTED" and c["figure"] != "residence"]
