"""Time from launching ``furitsuke`` to a window showing the demo.

    python bench/bench_startup.py [--runs 3] [--exe furitsuke]

Runs the program as a user would (a subprocess; under ``xvfb-run`` when there
is no ``$DISPLAY``) with an empty ``$FURITSUKE_HOME`` first ("first run": the
demo song and library are generated), then again with the same folder
("warm"). The program runs a tiny script once the demo has loaded
(``FURITSUKE_TEST_SCRIPT``, see app/main.py) that lets the window paint, prints
``ready <seconds since launch>`` and quits. Targets: first < 15 s, warm < 5 s.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

READY_SCRIPT = """
import time
for _ in range(5):
    app.processEvents()
window.repaint()
app.processEvents()
print("ready", flush=True)
app.quit()
"""


def launch(cmd: list[str], home: Path, script: Path, timeout: float) -> float:
    env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_TEST_SCRIPT=str(script), FURITSUKE_RESTORE="no")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = None
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("ready"):
            ready = time.perf_counter() - t0
            break
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    if ready is None:
        raise SystemExit(f"the program never reported ready (exit {proc.returncode}):\n{err[-2000:]}")
    return ready


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="warm launches to time (default 3)")
    ap.add_argument("--exe", default=None, help="program to launch (default: this Python running app.launcher)")
    ap.add_argument("--timeout", type=float, default=120.0)
    args = ap.parse_args()

    if args.exe:
        cmd = [args.exe, "--demo"]
    else:
        cmd = [sys.executable, "-c", "import sys; from app.launcher import entry; sys.exit(entry())", "--demo"]
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        if shutil.which("xvfb-run") is None:
            raise SystemExit("no $DISPLAY and no xvfb-run")
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24"] + cmd
    work = Path(tempfile.mkdtemp(prefix="furitsuke-bench-"))
    try:
        script = work / "ready.py"
        script.write_text(READY_SCRIPT, encoding="utf-8")
        home = work / "home"
        home.mkdir()
        first = launch(cmd, home, script, args.timeout)
        warm = [launch(cmd, home, script, args.timeout) for _ in range(args.runs)]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"command: {' '.join(cmd)}")
    print(f"first run (empty FURITSUKE_HOME, demo generated): {first:.2f} s   (target < 15 s)")
    print(f"warm run, median of {len(warm)}: {statistics.median(warm):.2f} s   "
          f"(all: {', '.join(f'{w:.2f}' for w in warm)}; target < 5 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
