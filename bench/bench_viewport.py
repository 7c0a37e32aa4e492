"""Frame rate of the main viewport alone and with the six candidate previews drawing at once.

Run under Xvfb (Mesa llvmpipe) at the editor's default window size:

    xvfb-run -a -s "-screen 0 1600x1000x24" python bench/bench_viewport.py [--seconds 4] [--repeat 3] [--bvh FILE]
        [--dancers 6]

A 1400x900 window holds the viewport and a 2x3 grid of 220x200 previews (the
main window's default layout); a timer sets every visible view to the playing
time as fast as the event loop allows and counts the frames each view draws.
Prints the GL renderer, frames per second per phase, and the CPU cost of
building one figure's mesh. Target: >= 30 fps with all seven views. ``--dancers N`` adds a phase:
the viewport alone with a group of N (the dance N times, 1.5 m apart, each in its colour; issue
26's target: >= 30 fps with 6 dancers at 1400x900).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from PySide6.QtCore import QTimer  # noqa: E402
from PySide6.QtGui import QSurfaceFormat  # noqa: E402
from PySide6.QtWidgets import QApplication, QGridLayout, QHBoxLayout, QWidget  # noqa: E402


def procedural_dance(seconds=16.0, fps=30.0):
    """A canonical motion that moves every limb and travels (mesh cost does not depend on the moves)."""
    from engine.motion import quat
    from engine.motion.skeleton import J, rest_motion

    n = int(seconds * fps)
    m = rest_motion(n, fps)
    t = np.arange(n) / fps
    beat = 2 * np.pi * t * 2.0  # 120 BPM

    def about(axis, angle):
        axis = np.asarray(axis, dtype=float)
        half = np.asarray(angle) / 2
        return np.concatenate([np.sin(half)[:, None] * axis, np.cos(half)[:, None]], axis=1)

    m.local_rot[:, J["LeftArm"]] = about((0, 0, 1), -0.6 + 0.9 * np.sin(beat / 2))
    m.local_rot[:, J["RightArm"]] = about((0, 0, 1), 0.6 + 0.9 * np.sin(beat / 2 + 1))
    m.local_rot[:, J["LeftForeArm"]] = about((0, 1, 0), 0.8 + 0.6 * np.sin(beat))
    m.local_rot[:, J["RightForeArm"]] = about((0, 1, 0), -0.8 - 0.6 * np.sin(beat))
    m.local_rot[:, J["LeftUpLeg"]] = about((1, 0, 0), -0.4 * np.maximum(np.sin(beat / 2), 0))
    m.local_rot[:, J["LeftLeg"]] = about((1, 0, 0), 0.8 * np.maximum(np.sin(beat / 2), 0))
    m.local_rot[:, J["RightUpLeg"]] = about((1, 0, 0), -0.4 * np.maximum(-np.sin(beat / 2), 0))
    m.local_rot[:, J["RightLeg"]] = about((1, 0, 0), 0.8 * np.maximum(-np.sin(beat / 2), 0))
    m.local_rot[:, J["Hips"]] = quat.from_yaw(0.5 * np.sin(beat / 8))
    m.root_pos[:, 0] = 0.8 * np.sin(beat / 16)
    m.root_pos[:, 1] -= 0.03 * (1 + np.cos(beat))
    return m


def load_motion(bvh: str | None):
    if bvh:
        from engine.formats.takes import load_canonical

        return load_canonical(bvh), Path(bvh).name
    return procedural_dance(), "procedural dance"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="measuring time per phase")
    ap.add_argument("--bvh", help="a BVH file to play instead of the procedural dance")
    ap.add_argument("--dancers", type=int, default=6, help="dancers in the group phase (1: no group phase)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per phase; the best is reported (other processes share the CPU)")
    args = ap.parse_args(argv)

    from app.views.gl_renderer import surface_format

    QSurfaceFormat.setDefaultFormat(surface_format())
    app = QApplication.instance() or QApplication(sys.argv[:1])
    from app.views.skeleton_view import SkeletonView

    motion, name = load_motion(args.bvh)

    window = QWidget()
    window.setWindowTitle("bench_viewport")
    window.resize(1400, 900)
    row = QHBoxLayout(window)
    panel = QWidget()
    grid = QGridLayout(panel)
    grid.setContentsMargins(4, 4, 4, 4)
    previews = []
    for i in range(6):
        p = SkeletonView(mode="preview")
        p.setFixedSize(220, 200)
        p.set_motion(motion)
        seg = 2.0 * (i % 4)
        p.set_loop(seg, seg + 2.0)
        p.set_label(f"candidate {i + 1}")
        grid.addWidget(p, i // 2, i % 2)
        previews.append(p)
    viewport = SkeletonView(mode="viewport")
    viewport.set_motion(motion)
    row.addWidget(panel)
    row.addWidget(viewport, 1)
    window.show()
    for _ in range(20):
        app.processEvents()
    time.sleep(0.2)
    app.processEvents()
    print(f"GL renderer: {viewport.renderer_string()}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {os.cpu_count()} CPUs, load average {load:.1f} (other processes share llvmpipe's cores), "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'default')}")
    if viewport.gl_error():
        print(f"OpenGL unavailable: {viewport.gl_error()}")
        return 1
    print(f"motion: {name}, {motion.n_frames} frames at {motion.fps:g} fps")
    print(f"window {window.width()}x{window.height()}, viewport {viewport.width()}x{viewport.height()}, "
          f"previews {previews[0].width()}x{previews[0].height()}")

    # CPU cost of one figure's mesh (the per-frame numpy work of each view).
    g = viewport._geometry
    pts = viewport._points
    t0 = time.perf_counter()
    reps = 300
    for k in range(reps):
        g.build(pts[k % len(pts)])
    build_ms = (time.perf_counter() - t0) / reps * 1e3
    print(f"figure mesh: {g.n_vertices} vertices, {len(g.indices) // 3} triangles, built in {build_ms:.2f} ms")

    def run_phase(views, seconds, interval_ms=0):
        start = time.monotonic()
        cpu0 = time.process_time()
        counts0 = [v.frames_drawn for v in views]

        def tick():
            now = time.monotonic() - start
            for v in views:
                v.set_time(now)

        timer = QTimer()
        timer.setInterval(interval_ms)
        timer.timeout.connect(tick)
        timer.start()
        while time.monotonic() - start < seconds:
            app.processEvents()
        timer.stop()
        elapsed = time.monotonic() - start
        frames = max(views[0].frames_drawn - counts0[0], 1)
        cpu_ms = (time.process_time() - cpu0) / frames * 1e3
        return [(v.frames_drawn - c) / elapsed for v, c in zip(views, counts0)], cpu_ms

    def best_of(views, interval_ms=0):
        runs = [run_phase(views, args.seconds, interval_ms) for _ in range(max(args.repeat, 1))]
        best = max(runs, key=lambda r: min(r[0]))
        return best[0], best[1], [round(min(r[0]), 1) for r in runs]

    # Capacity: every view blends between frames, so every tick is a redraw of all of them.
    for v in [viewport] + previews:
        v.set_interpolate(True)
    # Viewport alone: the same layout, the previews standing still (not redrawn).
    rates, cpu_ms, runs = best_of([viewport])
    print(f"viewport alone:          {rates[0]:6.1f} fps   ({cpu_ms:.1f} ms CPU per frame, all threads; runs {runs})")
    rates, cpu_ms, runs = best_of([viewport] + previews)
    print(f"viewport + 6 previews:   {rates[0]:6.1f} fps (viewport), previews {min(rates[1:]):.1f}-{max(rates[1:]):.1f} fps"
          f"   ({cpu_ms:.1f} ms CPU per frame; runs {runs})")
    worst = min(rates)
    print(f"target >= 30 fps with all seven views drawing at once: {'met' if worst >= 30 else 'NOT met'} "
          f"(slowest view {worst:.1f} fps)")
    # What the editor does: Playback ticks at 60 Hz, views on their automatic
    # setting (whole frames on software GL: a redraw only when the frame changes).
    for v in [viewport] + previews:
        v.set_interpolate(None)
    paced, cpu_ms, runs = best_of([viewport] + previews, interval_ms=16)
    print(f"editor setting, 60 Hz clock: {paced[0]:5.1f} fps (viewport), previews "
          f"{min(paced[1:]):.1f}-{max(paced[1:]):.1f} fps (at most the motion's {motion.fps:g} fps"
          f"{' on software GL' if not viewport.interpolating() else ''})")
    if args.dancers > 1:
        group_phase(viewport, motion, args.dancers, best_of)
    window.close()
    return 0


def group_phase(viewport, motion, n: int, best_of) -> None:
    """The viewport with ``n`` dancers (the dance beside itself, 1.5 m apart), blending every tick."""
    from dataclasses import replace

    colours = ["#e69f00", "#56b4e9", "#009e73", "#f0e442", "#cc79a7", "#d55e00"]
    others = []
    for i in range(1, n):
        root = motion.root_pos.copy()
        root[:, 0] += 1.5 * i
        others.append(replace(motion, root_pos=root))
    viewport.set_companions(others, [colours[i % 6] for i in range(1, n)], tint=colours[0])
    viewport.set_follow(False)
    viewport.camera.distance *= 2.0
    viewport.set_interpolate(True)
    rates, cpu_ms, runs = best_of([viewport])
    print(f"viewport, {n} dancers:     {rates[0]:6.1f} fps   ({cpu_ms:.1f} ms CPU per frame; runs {runs}); "
          f"target >= 30 fps: {'met' if rates[0] >= 30 else 'NOT met'}")


if __name__ == "__main__":
    sys.exit(main())
