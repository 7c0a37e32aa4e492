"""What ``./setup.sh start`` adds to a start when nothing changed (issue 27 item 2): prints figures.

    python bench/bench_setup.py [--runs 5]

Times, in wall and CPU seconds (children included), ``./setup.sh start --version``
(the set-up's checks, then ``furitsuke --demo --version``, which prints the version
and exits before any window) against ``.venv/bin/furitsuke --version`` alone, in this
checkout (its ``.venv`` must exist: run ``./setup.sh start`` once). The first run of
the set-up may install (a changed ``pyproject.toml``); it is reported apart.
Target: the set-up adds well under a second to a start.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def timed(cmd) -> tuple[float, float, str]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=1800)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, r.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    if not (REPO / ".venv" / "bin" / "furitsuke").exists():
        raise SystemExit("no .venv here: run ./setup.sh start once first")
    os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/numba_bench_setup")
    first = timed(["bash", "setup.sh", "start", "--version"])
    print(f"first ./setup.sh start --version: {first[0]:.2f} s wall, {first[1]:.2f} s CPU"
          f"{' (installed)' if 'installing' in first[2] else ''}")
    rows = {"./setup.sh start --version": ["bash", "setup.sh", "start", "--version"],
            "furitsuke --version": [str(REPO / ".venv" / "bin" / "furitsuke"), "--version"]}
    for name, cmd in rows.items():
        runs = [timed(cmd) for _ in range(args.runs)]
        print(f"{name:28s} median {statistics.median(r[0] for r in runs):.2f} s wall, "
              f"{statistics.median(r[1] for r in runs):.2f} s CPU ({args.runs} runs)")


if __name__ == "__main__":
    main()
