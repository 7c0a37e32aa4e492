"""Time from launching ``furitsuke`` to the first moving figure on the demo.

    python bench/bench_startup.py [--runs 3] [--exe furitsuke] [--shots DIR]

Runs the program as a user would (a subprocess, on the display this script has;
with no ``$DISPLAY`` the script runs itself again under ``xvfb-run``): first
with an empty ``$FURITSUKE_HOME`` ("first start": the demo song and library
are made), then again with the same folder ("warm"). Inside the program a
tiny script (``FURITSUKE_TEST_SCRIPT``, see app/main.py), run once the demo has
loaded, watches the candidate previews and the main view, prints ``moving``
when a figure has drawn two different frames, with the program's own marks of
its steps (``app/startup_marks.py``: window shown, first paint, demo made,
library opened, song loaded, dance generated, ...), then quits. Times are
seconds since launch, as seen by this script. ``--shots DIR`` saves the screen 2 s after the
first start's launch and at its first moving figure.

Targets (issue 17): first start < 10 s, warm < 3 s to the first moving figure.
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

WATCH_SCRIPT = """
from PySide6.QtCore import QTimer
try:
    from app.startup_marks import MARKS, mark
except ImportError:  # an older build (--repo): no marks
    MARKS, mark = [], lambda name: None
mark("demo installed")
seen = {}
def views():
    out = [c.view for c in window.panel.cells if c.seg_id is not None]
    if window.viewport.motion() is not None:
        out.append(window.viewport)
    return out
def check():
    for v in views():
        f = v.current_frame()
        before = seen.setdefault(id(v), (f, v.frames_drawn))
        if f != before[0] and v.frames_drawn > before[1]:
            mark("moving")
            for name, t in MARKS:
                print(f"mark {t!r} {name}", flush=True)
            print("moving", flush=True)
            timer.stop()
            window.undo_stack.setClean()
            QTimer.singleShot(300, app.quit)
            return
timer = QTimer(window)
timer.timeout.connect(check)
timer.start(15)
"""


def _screen_grabber():
    from PySide6.QtGui import QGuiApplication

    app = QGuiApplication.instance() or QGuiApplication([sys.argv[0]])
    return app


def _grab(path: Path) -> None:
    from PySide6.QtGui import QGuiApplication

    app = _screen_grabber()
    screen = QGuiApplication.primaryScreen()
    app.processEvents()
    pix = screen.grabWindow(0)
    pix.scaledToWidth(min(pix.width(), 1000)).save(str(path))


def _children_cpu() -> float:
    """User + system CPU seconds of the finished child processes (theirs included): less
    sensitive than wall time to the other engineers' load on this shared machine."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def launch(cmd: list[str], home: Path, script: Path, timeout: float, shots: Path | None = None,
           repo: Path = REPO) -> dict:
    env = dict(os.environ, FURITSUKE_HOME=str(home), FURITSUKE_TEST_SCRIPT=str(script), FURITSUKE_RESTORE="no",
               PYTHONPATH=str(repo) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    epoch0 = time.time()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(repo))
    times: dict = {"marks": []}
    if shots is not None:
        def at_two():
            time.sleep(max(0.0, 2.0 - (time.perf_counter() - t0)))
            if proc.poll() is None and "moving" not in times:
                times["shot_2s"] = shots / "first_start_2s.png"
        threading.Thread(target=at_two, daemon=True).start()
    assert proc.stdout is not None
    reader_done = threading.Event()

    def read():
        for line in proc.stdout:
            if line.startswith("mark "):
                _, t, name = line.rstrip("\n").split(" ", 2)
                times["marks"].append((name, float(t) - epoch0))
            if line.startswith("moving"):
                times["moving"] = time.perf_counter() - t0
        reader_done.set()

    threading.Thread(target=read, daemon=True).start()
    grabbed_2s = grabbed_moving = False
    while not reader_done.is_set() and time.perf_counter() - t0 < timeout:
        if shots is not None and not grabbed_2s and "shot_2s" in times:
            _grab(times["shot_2s"])
            grabbed_2s = True
        if shots is not None and not grabbed_moving and "moving" in times:
            time.sleep(0.1)
            _grab(shots / "first_start_moving.png")
            grabbed_moving = True
        time.sleep(0.01)
    try:
        _, err = proc.communicate(timeout=max(1.0, timeout - (time.perf_counter() - t0)))
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    if "moving" not in times:
        raise SystemExit(f"no moving figure within {timeout:.0f} s (exit {proc.returncode}):\n{err[-2000:]}")
    times["cpu"] = _children_cpu() - cpu0  # the whole run, to its exit (about 0.3 s after the moving figure)
    return times


def _steps(times: dict) -> str:
    """The program's own marks (app/startup_marks.py), in order: 'run 0.31, QApplication 0.52, ...'."""
    return ", ".join(f"{name} {t:.2f}" for name, t in sorted(times["marks"], key=lambda m: m[1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="warm launches to time (default 3)")
    ap.add_argument("--exe", default=None, help="program to launch (default: this Python running app.launcher)")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--shots", type=Path, default=None, help="folder for screenshots of the first start")
    ap.add_argument("--repo", type=Path, default=REPO,
                    help="the source tree to start (default this one; e.g. an export of an older commit, to compare)")
    args = ap.parse_args()

    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        if shutil.which("xvfb-run") is None:
            raise SystemExit("no $DISPLAY and no xvfb-run")
        return subprocess.call(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", sys.executable] + sys.argv)
    if args.exe:
        cmd = [args.exe, "--demo"]
    else:
        cmd = [sys.executable, "-c", "import sys; from app.launcher import entry; sys.exit(entry())", "--demo"]
    if args.shots:
        args.shots.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="furitsuke-bench-"))
    try:
        script = work / "watch.py"
        script.write_text(WATCH_SCRIPT, encoding="utf-8")
        home = work / "home"
        home.mkdir()
        first = launch(cmd, home, script, args.timeout, args.shots, repo=args.repo)
        warm_runs = [launch(cmd, home, script, args.timeout, repo=args.repo) for _ in range(args.runs)]
        warm = [w["moving"] for w in warm_runs]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"command: {' '.join(cmd)}   (source: {args.repo})")
    print(f"load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores")
    print(f"first start (empty FURITSUKE_HOME, demo made) to the first moving figure: {first['moving']:.2f} s"
          "   (target < 10 s)")
    print(f"warm start to the first moving figure, median of {len(warm)}: {statistics.median(warm):.2f} s   "
          f"(all: {', '.join(f'{w:.2f}' for w in warm)}; target < 3 s)")
    warm_cpu = ", ".join(f"{w['cpu']:.2f}" for w in warm_runs)
    print(f"CPU seconds (user + system, all processes): first {first['cpu']:.2f}, warm {warm_cpu}")
    print("steps (s since launch): " + _steps(first))
    for w in warm_runs:
        print("  warm:                 " + _steps(w))
    if args.shots:
        print(f"screenshots in {args.shots}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
