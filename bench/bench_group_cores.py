"""Would the group's renders pay on two cores? Six own dancers' renders serial, on two threads and on
a two-process pool (record 048).

The plans of six own dancers on the 3-minute grid of ``bench_group.py`` are made once; then, in turn,
``--runs`` times: the six ``compose.render`` serial in this process, on a two-thread pool (one shared
per-take cache), and on a ``spawn`` process pool of two (each worker imports the engine and opens the
library; started, and its caches warmed, before any timing: the best a pool kept alive could do; the
engine is imported inside ``main``, as a ``spawn`` worker imports this module again). Each
row is the least CPU and the least wall of its runs (the pool's CPU: this process's and the workers'
renders'), with the CPU/wall of the threads' passes (above 1 only when the two threads ran at once),
the pool's start-up measured apart, and whether every pooled dance equals the serial one.

    python bench/bench_group_cores.py --db LIB.sqlite [--runs 5]
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing as mp
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
_worker: dict = {}  # a pool worker's library and per-take caches


def _start_worker(db: str, root: str) -> None:
    sys.path.insert(0, root)
    from engine.library.store import Library as Lib

    _worker["lib"], _worker["shared"] = Lib.open(db), {}
    _worker["lib"].features


def _ready(_) -> int:
    return os.getpid()


def _render_in_worker(job):
    from engine.dance import compose as comp

    song, the_plan = job
    c0 = time.process_time()
    dance = comp.render(_worker["lib"], song, the_plan, shared=_worker["shared"])
    return dance, time.process_time() - c0


def _same(a, b) -> bool:
    return all(np.array_equal(x.motion.root_pos, y.motion.root_pos) and
               np.array_equal(x.motion.local_rot, y.motion.local_rot) for x, y in zip(a, b))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from bench.bench_group import grid_song
    from engine.dance import compose
    from engine.group import modes as md
    from engine.library.store import Library

    lib, song = Library.open(a.db), grid_song(3.0)
    compose.generate(lib, song, {})  # the library's arrays loaded once, as in the editor
    plans = md.plan_group(lib, song, 6, [md.whole_song("own", 6, len(song.bar_beats))])
    shared: dict = {}
    serial = [compose.render(lib, song, p, shared=shared) for p in plans]
    threads = cf.ThreadPoolExecutor(2)
    r0, w0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    pool = cf.ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=_start_worker,
                                  initargs=(str(a.db), str(ROOT)))
    list(pool.map(_ready, range(4)))
    up = time.perf_counter() - w0
    jobs = [(song, p) for p in plans]
    rendered = sum(g[1] for g in pool.map(_render_in_worker, jobs * 2))  # both workers' caches warm
    print(f"pool start-up: two workers ready in {up:.2f} s wall", flush=True)
    best = {k: [np.inf, np.inf] for k in ("serial", "threads", "pool")}
    shares, same = [], True
    for _ in range(a.runs):
        for name in best:
            c0, w0 = time.process_time(), time.perf_counter()
            if name == "serial":
                out, extra = [compose.render(lib, song, p, shared=shared) for p in plans], 0.0
            elif name == "threads":
                out, extra = list(threads.map(lambda p: compose.render(lib, song, p, shared=shared), plans)), 0.0
            else:
                got = list(pool.map(_render_in_worker, jobs))
                out, extra = [g[0] for g in got], sum(g[1] for g in got)
                rendered += extra
            c, w = time.process_time() - c0 + extra, time.perf_counter() - w0
            best[name] = [min(best[name][0], c), min(best[name][1], w)]
            shares += [c / w] if name == "threads" else []
            same &= _same(serial, out)
    threads.shutdown()
    pool.shutdown()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    start_cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime - rendered  # reaped once shut down
    for name, (c, w) in best.items():
        print(f"six own renders, {name}: CPU {c:.3f} s, wall {w:.3f} s (least of {a.runs})", flush=True)
    print(f"threads' CPU/wall {min(shares):.2f}–{max(shares):.2f}; the workers' CPU beyond their renders "
          f"(start-up, pickling) {start_cpu:.2f} s; "
          f"every dance the serial one's: {same}; load {os.getloadavg()[0]:.1f}", flush=True)


if __name__ == "__main__":
    main()
