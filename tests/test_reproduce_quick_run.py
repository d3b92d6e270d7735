"""The README's reproduce command end to end (slow: several minutes)."""

import json
import resource
import subprocess
import sys

import pytest

from tumbler import reproduce as R


@pytest.mark.slow
def test_quick_run_makes_every_panel(tmp_path):
    out = tmp_path / "paper-figures"
    p = subprocess.run([sys.executable, "-m", "tumbler.cli", "reproduce", "--quick", "--out", str(out),
                        "--no-progress"], capture_output=True, text=True, timeout=3600)
    assert p.returncode == 0, p.stderr[-3000:]
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    text = (out / "summary.json").read_text()
    js = json.loads(text, parse_constant=lambda tok: pytest.fail(f"non-strict JSON token {tok}"))
    assert set(js["panels"]) == set(R.PANELS)
    for name, r in js["panels"].items():
        assert r["status"] == "done", (name, r["status"])
        for f in r["files"]:
            assert (out / f).stat().st_size > 1000, f
    assert (out / "video1.gif").exists() and (out / "video2.gif").exists()
    assert not [c for c in js["claims"] if c["verdict"] == "CONTRADICTED" and c["figure"] != "residence"]
    # the memory estimate checked before the run is an upper bound of its peak
    est = R.estimate_memory(R.Settings.for_mode(True), None)["total"]
    print(f"quick run: peak RSS {peak / 1e6:.0f} MB, estimate {est / 1e6:.0f} MB")
    assert peak <= est
