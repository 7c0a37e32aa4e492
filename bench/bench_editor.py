"""The editor's responsiveness: event-loop stalls during Generate on a large library,
the GUI-thread cost of selecting a bar and of Search, and time to the window.

    python bench/bench_editor.py [--segments 10000] [--library PATH] [--runs 2]

Under ``xvfb-run -a -s "-screen 0 1600x1000x24"`` the GL views draw for real;
without a display it runs offscreen (the GL views then paint nothing).

- A 10 ms QTimer runs on the GUI thread while the main window's Generate runs
  on its worker; the printed "worst stall" is the longest gap between two
  ticks beyond the 10 ms period (target: under 100 ms).
- The library is the built-in demo's takes added again and again through
  ``Library.add_take`` until it holds ``--segments`` segments (kept at
  ``--library`` to reuse between runs).
- "window shown" is the time from creating the QApplication to the main
  window's first paint with the demo song and library open (in-process; the
  whole-program start-up is bench/bench_startup.py).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from _grow import grow_library  # noqa: E402

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# The bench's own user folder (demo, settings), never the user's.
os.environ.setdefault("FURITSUKE_HOME", str(Path(tempfile.gettempdir()) / "furitsuke_bench_home"))


def build_library(path: Path, target: int):
    from engine.demo.bundle import ensure_demo
    from engine.library.store import Library

    demo = ensure_demo()
    with Library.open(demo.library_path) as src:
        n, k, seconds = grow_library(src, path, target)
    print(f"library: {n} segments from {k} takes, built in {seconds:.1f} s")


class StallMeter:
    """Gaps between ticks of a 10 ms GUI-thread timer."""

    def __init__(self):
        from PySide6.QtCore import QElapsedTimer, QTimer

        self.clock = QElapsedTimer()
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(self._tick)
        self.gaps: list[float] = []
        self._last = None

    def _tick(self):
        now = self.clock.nsecsElapsed() / 1e6
        if self._last is not None:
            self.gaps.append(now - self._last)
            self.ends.append(now)
        self._last = now

    def now(self) -> float:
        return self.clock.nsecsElapsed() / 1e6

    def start(self):
        self.gaps, self.ends, self._last = [], [], None
        self.clock.start()
        self.timer.start()

    def stop(self):
        self.timer.stop()
        return self.gaps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--segments", type=int, default=10000)
    ap.add_argument("--library", type=Path, default=Path(tempfile.gettempdir()) / "furitsuke_bench_editor.sqlite")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--previews", action="store_true", help="keep a bar selected (six previews animating) during Generate")
    args = ap.parse_args(argv)

    t_start = time.perf_counter()
    from PySide6.QtCore import QCoreApplication, QEventLoop, Qt, QTimer
    from PySide6.QtGui import QSurfaceFormat
    from PySide6.QtWidgets import QApplication

    from app.views.gl_renderer import surface_format

    QSurfaceFormat.setDefaultFormat(surface_format())
    QCoreApplication.setAttribute(Qt.AA_ShareOpenGLContexts)
    app = QApplication([sys.argv[0]])
    from app.views.main_window import MainWindow

    win = MainWindow(interactive=False)
    win.show()
    win.document.load_demo()
    win.wait_idle(600)
    painted = {}
    win.repaint()
    app.processEvents()
    painted["t"] = time.perf_counter()
    print(f"window shown with the demo: {painted['t'] - t_start:.2f} s after start (in-process, {QApplication.platformName()})")

    from engine.library.store import Library

    print("(Generate runs with " + ("six previews animating" if args.previews else
          "no bar selected, so the previews are idle") + "; the GL views' own frame cost is bench/bench_viewport.py's)")
    lib_path = args.library
    if lib_path.exists():
        with Library.open(lib_path) as probe:
            have = len(probe)
        if have < args.segments:
            build_library(lib_path, args.segments)
    else:
        build_library(lib_path, args.segments)
    t0 = time.perf_counter()
    lib = Library.open(lib_path)
    _ = lib.features
    print(f"library opened: {len(lib)} segments in {(time.perf_counter() - t0) * 1000:.0f} ms")
    win.model.set_library(lib, lib_path)
    m = win.model

    def spin(ms):
        loop = QEventLoop()
        QTimer.singleShot(ms, loop.quit)
        loop.exec()

    # Selecting a bar: the first page is found on a worker, then six previews are fitted.
    meter = StallMeter()
    sel, stalls, shown = [], [], []
    # connected after the panel: runs once the panel has shown the page
    seen = {}
    m.pageReady.connect(lambda bar: seen.setdefault("t", time.perf_counter()))
    for bar in (3, 7, 11):
        meter.start()
        seen.clear()
        t0 = time.perf_counter()
        m.set_selection(bar)
        win.wait_idle(60)
        sel.append((time.perf_counter() - t0) * 1000)
        shown.append((seen.get("t", float("nan")) - t0) * 1000)
        spin(30)
        stalls.append(max(meter.stop()) - 10.0)
    print(f"select a bar -> six candidates shown: median {statistics.median(sel):.0f} ms, max {max(sel):.0f} ms; "
          f"worst event-loop stall meanwhile {max(stalls):.0f} ms (to the editor idle: the next press's "
          f"preparation included; to the page in the panel: median {statistics.median(shown):.0f} ms, "
          f"max {max(shown):.0f} ms)")
    from engine.search import session as engine_search

    def presses(n):
        """Press Search ``n`` times, each after the creator looked at the page
        (the editor idle, its preparation of the next press done): ms from the
        press to the new page in the model."""
        bar = m.selected_bar
        out = []
        for _ in range(n):
            win.wait_idle(60)
            spin(300)
            before = m.searches.page(bar)
            t0 = time.perf_counter()
            win.search()
            while m.searches.page(bar) == before and time.perf_counter() - t0 < 60:
                spin(1)
            out.append((time.perf_counter() - t0) * 1000)
        win.wait_idle(60)
        return out

    prepared = presses(5)
    rows = engine_search.PREPARE_ROWS
    engine_search.PREPARE_ROWS = 1 << 62  # the press as before: nothing prepared
    cold = presses(5)
    engine_search.PREPARE_ROWS = rows
    print(f"Search on {len(lib)} segments (worker), press to new page, after looking at the page: median "
          f"{statistics.median(prepared):.0f} ms, max {max(prepared):.0f} ms (the next press prepared while it "
          f"was shown); without the preparation: median {statistics.median(cold):.0f} ms, max {max(cold):.0f} ms")

    def idle_stall(label):
        spin(100)
        meter.start()
        spin(1500)
        gaps = meter.stop()
        print(f"idle, {label}: worst event-loop stall {max(gaps) - 10:.0f} ms, median gap "
              f"{statistics.median(gaps):.0f} ms over {len(gaps)} ticks")

    idle_stall("six previews animating")
    if not args.previews:
        m.set_selection(None)
        idle_stall("no previews")
    applied = {}
    m.barsChanged.connect(lambda: applied.setdefault("t", meter.now()))
    for run in range(args.runs):
        spin(200)
        applied.clear()
        meter.start()
        t0 = time.perf_counter()
        win.document.generate()
        win.wait_idle(1200)
        dt = time.perf_counter() - t0
        spin(100)
        gaps = meter.stop()
        if m.dance is None:
            print("Generate failed:", win.errors)
            return 1
        t_apply = applied.get("t", float("inf"))
        # gaps that ended before the result was applied: the job alone
        during = [g for g, e in zip(gaps, meter.ends) if e < t_apply]
        apply_gap = max([g for g, e in zip(gaps, meter.ends) if e >= t_apply] or [float("nan")])
        worst = max(during) - 10.0 if during else float("nan")
        p99 = sorted(during)[int(0.99 * (len(during) - 1))] - 10.0 if during else float("nan")
        label = "first" if run == 0 else "again"
        print(f"Generate {label}: {dt:.2f} s for {m.n_bars} bars on {len(lib)} segments")
        print(f"  while the worker ran: worst event-loop stall {worst:.0f} ms, p99 {p99:.0f} ms over "
              f"{len(during)} ticks (target < 100 ms)")
        print(f"  applying the result on the GUI thread (command, timeline, viewport FK): {apply_gap - 10.0:.0f} ms")
        win.undo_stack.undo()
    win.undo_stack.setClean()
    win.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
