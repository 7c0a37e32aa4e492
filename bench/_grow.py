"""Shared by the benchmarks: a large library made by re-adding a small one's takes."""
from __future__ import annotations

import time
from pathlib import Path


def grow_library(src, path: Path, target: int):
    """Fill a new library at ``path`` with copies of ``src``'s takes until it holds ``target`` segments.

    Returns ``(segments, takes_added, seconds)``; the new library is closed.
    """
    from engine.library.store import Library

    takes = src.takes
    motions = [src.take_motion(t.id) for t in takes]
    bpms = [t.bpm for t in takes]
    big = Library.open(path)
    t0 = time.perf_counter()
    k = 0
    while len(big) < target:
        i = k % len(motions)
        big.add_take(motions[i], f"copy{k:05d}/{Path(takes[i].path).name}", bpm=bpms[i])
        k += 1
    n = len(big)
    big.close()
    return n, k, time.perf_counter() - t0
