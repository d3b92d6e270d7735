"""bench/run: discovery, RESULT parsing, one table, failures reported."""

import json
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import bench.__main__ as B  # noqa: E402


def test_parse_and_kinds():
    r = B.parse_results("x\nRESULT a 1.5e3 points/s\nRESULT b -2 ratio\nRESULT c 7 s\n"
                        "RESULT bad notanumber s\n  RESULT d .5 cells per s  \n")
    assert [(x["name"], x["value"], x["kind"]) for x in r] == [
        ("a", 1500.0, "throughput"), ("b", -2.0, "ratio"), ("c", 7.0, "other"), ("d", 0.5, "other")]
    assert r[3]["unit"] == "cells per s"


def _scripts(d: Path):
    (d / "bench_good.py").write_text("print('hello')\nprint('RESULT speed 2.5e6 points/s')\n"
                                     "print('RESULT speedup 4.0 ratio')\n")
    (d / "bench_bad.py").write_text("import sys\nprint('RESULT partial 1 s')\n"
                                    "sys.exit('boom: broken benchmark')\n")
    (d / "helper.py").write_text("raise SystemExit('not a benchmark')\n")


def test_runner_table(tmp_path):
    d = tmp_path / "bench"
    d.mkdir()
    _scripts(d)
    out = tmp_path / "res.md"
    rc = B.main(["--dir", str(d), "--out", str(out), "--timeout", "60"])
    assert rc == 1  # one script failed
    text = out.read_text()
    assert "| bench_good.py | speed | 2.500e+06 | points/s | throughput |" in text
    assert "| bench_good.py | speedup | 4 | ratio | ratio |" in text
    assert "bench_bad.py | failed (exit 1)" in text and "boom: broken benchmark" in text
    assert "helper.py" not in text
    assert "Machine:" in text and "cores" in text
    js = json.loads(out.with_suffix(".json").read_text())
    assert {r["script"] for r in js["runs"]} == {"bench_good.py", "bench_bad.py"}


def test_only_and_unknown(tmp_path, capsys):
    d = tmp_path / "bench"
    d.mkdir()
    _scripts(d)
    assert B.main(["--dir", str(d), "--out", str(tmp_path / "r.md"), "--only", "good"]) == 0
    assert B.main(["--dir", str(d), "--only", "nope"]) == 2
    assert "accepted: bench_bad, bench_good" in capsys.readouterr().err


def test_timeout(tmp_path):
    d = tmp_path / "bench"
    d.mkdir()
    (d / "bench_slow.py").write_text("import time\nprint('RESULT early 1 s', flush=True)\ntime.sleep(30)\n")
    r = B.run_script(d / "bench_slow.py", timeout=2)
    assert r["status"].startswith("failed (timeout")


def test_bench_run_script_lists_project_benchmarks():
    p = subprocess.run(["bash", str(ROOT / "bench" / "run"), "--list"], capture_output=True,
                       text=True, env={"PYTHON": sys.executable, "PATH": "/usr/bin:/bin"})
    assert p.returncode == 0, p.stderr
    assert set(p.stdout.split()) == {x.name for x in (ROOT / "bench").glob("bench_*.py")}
