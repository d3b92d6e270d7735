"""Run every ``bench/bench_*.py`` script and write one table of results.

Usage::

    python -m bench [--only NAME ...] [--out FILE] [--timeout SECONDS] [--dir DIR]

Each script runs in its own process (``sys.executable``); its ``RESULT`` lines
(see :mod:`bench`) are collected into a Markdown table together with the
machine's description, printed, and written atomically to ``--out``
(default ``bench/results.md``; a ``.json`` twin is written next to it).  A
script that fails or times out is listed as failed with the end of its error
output, and the exit status is 1.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULT_RE = re.compile(r"^RESULT\s+(\S+)\s+([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf|-inf)"
                       r"(?:\s+(.*\S))?\s*$")


def parse_results(text: str) -> list[dict]:
    """``RESULT name value unit`` lines of a script's output.

    >>> parse_results("noise\\nRESULT map_speed 1.5e6 points/s\\nRESULT speedup 3 ratio\\n")
    [{'name': 'map_speed', 'value': 1500000.0, 'unit': 'points/s', 'kind': 'throughput'}, \
{'name': 'speedup', 'value': 3.0, 'unit': 'ratio', 'kind': 'ratio'}]
    """
    out = []
    for line in text.splitlines():
        m = RESULT_RE.match(line.strip())
        if not m:
            continue
        unit = m.group(3) or ""
        out.append({"name": m.group(1), "value": float(m.group(2)), "unit": unit, "kind": kind_of(unit)})
    return out


def kind_of(unit: str) -> str:
    u = unit.strip().lower()
    if u in ("ratio", "x", "×"):
        return "ratio"
    if u.endswith("/s"):
        return "throughput"
    return "other"


def machine() -> dict:
    """Description of this machine (CPU, cores, memory, Python, key libraries)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = f"{int(line.split()[1]) / 2**20:.1f} GiB"
    except OSError:
        pass
    libs = {}
    for mod in ("numpy", "scipy", "numba", "flint", "dask"):
        try:
            libs[mod] = __import__(mod).__version__
        except Exception:  # not installed or no version
            pass
    return {"cpu": cpu, "cores": os.cpu_count(), "memory": mem, "os": platform.platform(),
            "python": sys.version.split()[0], "libraries": libs,
            "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime())}


def discover(directory: Path, only=None) -> list[Path]:
    scripts = sorted(Path(directory).glob("bench_*.py"))
    if only:
        known = {p.stem: p for p in scripts}
        want = []
        for n in only:
            key = n if n.startswith("bench_") else f"bench_{n}"
            key = key[:-3] if key.endswith(".py") else key
            if key not in known:
                raise ValueError(f"unknown benchmark {n!r}; accepted: {', '.join(sorted(known)) or '(none)'}")
            want.append(known[key])
        scripts = want
    return scripts


def run_script(path: Path, timeout: float) -> dict:
    t0 = time.perf_counter()
    env = dict(os.environ)
    env.setdefault("PYTHONUNBUFFERED", "1")
    try:
        proc = subprocess.run([sys.executable, str(path)], capture_output=True, text=True,
                              timeout=timeout, cwd=str(path.parent.parent), env=env)
        status = "ok" if proc.returncode == 0 else f"failed (exit {proc.returncode})"
        out, err = proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as exc:
        status = f"failed (timeout after {timeout:g} s)"
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        err = exc.stderr.decode() if isinstance(exc.stderr, bytes) else (exc.stderr or "")
    res = {"script": path.name, "status": status, "seconds": time.perf_counter() - t0,
           "results": parse_results(out)}
    if status != "ok":
        res["error_tail"] = "\n".join((err or out).strip().splitlines()[-5:])
    elif not res["results"]:
        res["status"] = "ok (no RESULT lines)"
    return res


def _fmt(v: float) -> str:
    if v != v or v in (float("inf"), float("-inf")):
        return str(v)
    a = abs(v)
    if a == 0 or 1e-3 <= a < 1e6:
        return f"{v:.4g}"
    return f"{v:.3e}"


def table(runs: list[dict], mach: dict) -> str:
    L = ["# tumbler benchmarks", "",
         f"Machine: {mach['cpu']}, {mach['cores']} cores, {mach['memory'] or '? memory'}; "
         f"{mach['os']}; Python {mach['python']}; "
         + ", ".join(f"{k} {v}" for k, v in mach["libraries"].items()) + f"; {mach['date_utc']} UTC.", "",
         "| script | result | value | unit | kind |", "|---|---|---|---|---|"]
    for r in runs:
        for x in r["results"]:
            L.append(f"| {r['script']} | {x['name']} | {_fmt(x['value'])} | {x['unit']} | {x['kind']} |")
    L += ["", "| script | status | seconds |", "|---|---|---|"]
    for r in runs:
        L.append(f"| {r['script']} | {r['status']} | {r['seconds']:.1f} |")
    for r in runs:
        if "error_tail" in r:
            L += ["", f"{r['script']}:", "```", r["error_tail"], "```"]
    return "\n".join(L) + "\n"


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these (pwi or bench_pwi)")
    ap.add_argument("--out", default=str(HERE / "results.md"), help="table file (Markdown)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per script")
    ap.add_argument("--dir", default=str(HERE), help=argparse.SUPPRESS)
    ap.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    args = ap.parse_args(argv)
    try:
        scripts = discover(Path(args.dir), args.only)
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return 2
    if args.list:
        for s in scripts:
            print(s.name)
        return 0
    mach = machine()
    runs = []
    for i, s in enumerate(scripts, 1):
        print(f"[bench {i}/{len(scripts)}] {s.name} ...", file=sys.stderr, flush=True)
        r = run_script(s, args.timeout)
        print(f"[bench {i}/{len(scripts)}] {s.name}: {r['status']}, {r['seconds']:.1f} s, "
              f"{len(r['results'])} results", file=sys.stderr, flush=True)
        runs.append(r)
    text = table(runs, mach)
    out = Path(args.out)
    _write(out, text)
    _write(out.with_suffix(".json"), json.dumps({"machine": mach, "runs": runs}, indent=1) + "\n")
    print(text)
    print(f"written: {out}", file=sys.stderr)
    return 1 if any(not r["status"].startswith("ok") for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
