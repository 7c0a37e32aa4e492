"""How soon a group Generate or re-stage stops when cancelled (issue 26): the longest stretch of
work between two cancellation points, in CPU seconds of the job's thread, and where it falls.

A cancel is seen at the next ``progress.check()`` (``engine.progress``): the longest stretch
between two checks is the longest a creator waits after pressing Cancel. The job runs once with
its progress's cancel flag timed at every look (the flag is shared by every sub-progress, so every
check anywhere is seen); the stretches are CPU seconds of the job's own thread (a loaded machine
stretches wall time, not these). ``--cancels N`` also cancels N real runs at evenly spread moments
of the job and prints the wall time from each cancel to the job ending.

The case: ``--dancers`` dancers on a ``--minutes`` 120 BPM grid, the line reversed every 8 bars
(everyone crosses over 8 counts: the solver's hard case), then the same dances staged again
(``engine.group.project.group_from_settings``, the editor's re-stage).

    python bench/bench_group_cancel.py --db LIB.sqlite [--dancers 6] [--minutes 1] [--cancels 8]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_group import changing_formations, grid_song  # noqa: E402
from engine.errors import Cancelled  # noqa: E402
from engine.group.group import generate_group  # noqa: E402
from engine.group.project import group_from_settings  # noqa: E402
from engine.library.store import Library  # noqa: E402
from engine.progress import Progress  # noqa: E402


class _TimedFlag(threading.Event):
    """A cancel flag that notes the job thread's CPU time and the stage at every look."""

    def __init__(self, progress):
        super().__init__()
        self.progress, self.looks = progress, []

    def is_set(self) -> bool:
        self.looks.append((time.thread_time(), getattr(self.progress.message, "code", str(self.progress.message))))
        return super().is_set()


def timed(progress: Progress) -> _TimedFlag:
    flag = _TimedFlag(progress)
    progress._cancel = flag  # every sub-progress made after this shares it
    return flag


def gaps(looks, t_end: float, top: int = 5) -> list[tuple[float, str]]:
    """The ``top`` longest stretches between looks (CPU s) with the stage each began in."""
    times = [t for t, _ in looks] + [t_end]
    out = [(times[i + 1] - times[i], looks[i][1]) for i in range(len(looks))]
    return sorted(out, reverse=True)[:top]


def run(job, label: str) -> float:
    progress = Progress()
    flag = timed(progress)
    t0 = time.thread_time()
    job(progress)
    t_end = time.thread_time()
    worst = gaps(flag.looks, t_end)
    print(f"{label}: {t_end - t0:.2f} CPU s, {len(flag.looks)} cancellation points; longest stretches "
          + ", ".join(f"{g:.3f} s ({stage})" for g, stage in worst), flush=True)
    return worst[0][0]


def wall_cancels(job, n: int, label: str) -> None:
    t0 = time.perf_counter()
    job(Progress())
    total = time.perf_counter() - t0
    waits = []
    for i in range(n):
        progress = Progress()
        at = total * (i + 0.5) / n
        timer = threading.Timer(at, lambda p=progress: (setattr(p, "asked", time.perf_counter()), p.cancel()))
        timer.start()
        try:
            job(progress)
        except Cancelled:
            waits.append(time.perf_counter() - progress.asked)
        timer.cancel()
    if waits:
        print(f"{label}: {len(waits)} cancels over a {total:.1f} s job: cancel to end median "
              f"{statistics.median(waits):.3f} s, worst {max(waits):.3f} s (wall)", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True)
    ap.add_argument("--dancers", type=int, default=6)
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--cancels", type=int, default=0)
    a = ap.parse_args(argv)
    lib = Library.open(a.db)
    song = grid_song(a.minutes)
    n_bars = len(song.bar_beats)
    forms = changing_formations("line", a.dancers, n_bars, 8, counts=8)

    def generate(progress):
        return generate_group(lib, song, a.dancers, formations=forms, mode="own", progress=progress)

    made = generate(None)
    assignments = [[int(s) for s in d.dance.assignments] for d in made.dancers]
    settings = {"formations": [f.to_json() for f in forms]}

    def restage(progress):
        return group_from_settings(settings, lib, song, assignments, [d.name for d in made.dancers],
                                   [d.colour for d in made.dancers], music_weight=1.0, fps=made.fps,
                                   progress=progress)

    run(generate, "generate")
    run(restage, "re-stage")
    if a.cancels:
        wall_cancels(generate, a.cancels, "generate")
        wall_cancels(restage, a.cancels, "re-stage")
    lib.close()


if __name__ == "__main__":
    main()
