"""Time one page of relevance-feedback search (SPEC §4) on large synthetic libraries.

    python bench/bench_search.py [--sizes 1000 10000 100000] [--repeats 5]

Features have the real shapes: ``eig_vecs (N, K, D) float32`` with K = 6 and
D = 3 × the number of feature links, orthonormal eigenvectors scattered around
a few hundred "move" signatures, eigenvalues summing to 1, rank-normalised
intensities, mirror twins in pairs. Prints, per library size, the median time
of: building a session, its first page, a Search with 1 good mark and one with
2 good marks; restoring that session (2 Searches in) from its JSON by replaying
its history (what opening a project costs a bar, once), and ``SearchSession.copy()``
(what the editor does before each press, to keep the state an undo puts back);
and the memory of the feature arrays and of a session's per-segment state (both
linear in N). Then the same Search with 1 good mark
made after ``SearchSession.prepare_search()`` (what the editor computes while
the page is on screen), and that preparation's own time. Target: < 50 ms per
page at 100,000; issue 12: at most 2.5 passes for "moves".
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.library.features import POSE_DIM  # noqa: E402
from engine.search.session import SearchSession  # noqa: E402
from engine.search import kernel as moves_kernel  # noqa: E402
from engine.library.signatures import DEFAULT_K, TRAJ_DIM  # noqa: E402


TAKE_SEGMENTS = 40


def synthetic_library(n: int, seed: int = 0, k: int = DEFAULT_K, d: int = POSE_DIM, moves: int = 300):
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(moves, k, d)).astype(np.float32)
    vecs = np.empty((n, k, d), dtype=np.float32)
    step = 20000
    for a in range(0, n, step):  # chunked so that generation itself stays small
        b = min(n, a + step)
        raw = centres[rng.integers(moves, size=b - a)] + 0.4 * rng.normal(size=(b - a, k, d)).astype(np.float32)
        q, _ = np.linalg.qr(raw.transpose(0, 2, 1))
        vecs[a:b] = q.transpose(0, 2, 1)
    vals = np.sort(rng.dirichlet(np.full(k, 1.5), size=n), axis=1)[:, ::-1].astype(np.float32)
    intensity = ((np.argsort(np.argsort(rng.random(n))) / max(n - 1, 1))).astype(np.float64)
    mirror = np.full(n, -1, dtype=np.int64)
    h = n // 2 * 2
    mirror[0:h:2], mirror[1:h:2] = np.arange(1, h, 2), np.arange(0, h, 2)
    # "moves" signatures, clustered like the eigenvectors (unit rows of TRAJ_DIM).
    tc = rng.normal(size=(moves, TRAJ_DIM)).astype(np.float32)
    traj = np.empty((n, TRAJ_DIM), dtype=np.float32)
    for a in range(0, n, step):
        b = min(n, a + step)
        t = tc[rng.integers(moves, size=b - a)] + 0.6 * rng.normal(size=(b - a, TRAJ_DIM)).astype(np.float32)
        traj[a:b] = t / np.linalg.norm(t, axis=1, keepdims=True)
    # Takes of TAKE_SEGMENTS consecutive rows (a twin beside its original, in its take), as a library
    # imported take by take: the later unmarked pages read them (engine.search.guided.spread_page).
    feats = SimpleNamespace(eig_vecs=vecs, eig_vals=np.ascontiguousarray(vals), intensity_norm=intensity,
                            mirror_row=mirror, traj=traj, take=np.arange(n, dtype=np.int64) // TAKE_SEGMENTS)
    return SimpleNamespace(ids=np.arange(1, n + 1, dtype=np.int64), features=feats)


_CPU = []  # CPU ms of the last timed call (all threads of this process)


def _ms(fn):
    c = time.process_time()
    t = time.perf_counter()
    out = fn()
    wall = (time.perf_counter() - t) * 1e3
    _CPU.append((time.process_time() - c) * 1e3)
    return wall, out


def bench(n: int, repeats: int, measure: str = "eros", focus: str = "paper") -> dict:
    lib = synthetic_library(n)
    f = lib.features
    sig = f.traj.nbytes if measure == "moves" else f.eig_vecs.nbytes + f.eig_vals.nbytes
    feat_bytes = sig + f.intensity_norm.nbytes + f.mirror_row.nbytes
    # One plain pass over the measure's feature array: the memory-bandwidth floor.
    arr = f.traj if measure == "moves" else f.eig_vecs.reshape(n, -1)
    ones = np.ones(arr.shape[1], dtype=np.float32)
    plain, cpu_plain = [], []

    def one_pass():  # timed next to each press, so that both see the same load
        for _ in range(2):
            plain.append(_ms(lambda: arr @ ones)[0])
            cpu_plain.append(_CPU[-1])

    rng = np.random.default_rng(1)
    build, first, one, two = [], [], [], []
    cpu_first, cpu_one, cpu_two = [], [], []
    prep, prepped, cpu_prepped = [], [], []
    replay, copied = [], []
    session_bytes = 0
    for r in range(repeats):
        bar = float(rng.random())
        t, s = _ms(lambda: SearchSession(lib, bar, measure=measure, focus=focus))
        build.append(t)
        t, page = _ms(s.first_page)
        first.append(t)
        cpu_first.append(_CPU[-1])
        # The same session twice: pressed cold, and pressed after prepare_search()
        # (what the editor does while the page is on screen).
        twin = SearchSession(lib, bar, measure=measure, focus=focus)
        twin.first_page()
        one_pass()
        t, page_cold = _ms(lambda: s.search(good=[page[0]]))
        one.append(t)
        cpu_one.append(_CPU[-1])
        prep.append(_ms(twin.prepare_search)[0])
        one_pass()
        t, page_prepped = _ms(lambda: twin.search(good=[page[0]]))
        prepped.append(t)
        cpu_prepped.append(_CPU[-1])
        assert page_prepped == page_cold, "a prepared press must give the cold press's page"
        page = page_cold
        t, page = _ms(lambda: s.search(good=[page[1], page[3]]))
        two.append(t)
        cpu_two.append(_CPU[-1])
        # A project opened: the bar's saved state restored by a replay. A press in
        # the editor: a copy of the live session, pressed (the original is the undo).
        saved = s.to_json()
        t, restored = _ms(lambda: SearchSession.from_json(saved, lib))
        replay.append(t)
        t, twin = _ms(s.copy)
        copied.append(t)
        session_bytes = s.nbytes
    med = lambda xs: float(np.median(xs))  # noqa: E731
    return dict(n=n, measure=measure, focus=focus, plain=med(plain), cpu_plain=med(cpu_plain), build=med(build), first=med(first), one=med(one), two=med(two),
                replay=med(replay), copied=med(copied), cpu_first=med(cpu_first), cpu_one=med(cpu_one), cpu_two=med(cpu_two),
                prep=med(prep), prepped=med(prepped), cpu_prepped=med(cpu_prepped),
                feat_mb=feat_bytes / 1e6, feat_per_seg=feat_bytes / n,
                session_mb=session_bytes / 1e6, session_per_seg=session_bytes / n)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    t = time.perf_counter()
    ready = moves_kernel.available()  # what a session's warm-up thread does before the first press
    print(f"moves kernel (engine/search/kernel.py): {'ready' if ready else 'not available, numpy'} after "
          f"{time.perf_counter() - t:.2f} s (numba import, compile or cache load); 'moves' libraries under 4,096 use numpy")
    threads = os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS") or "default"
    print(f"search bench: K={DEFAULT_K}, D={POSE_DIM}, page of 6, median of {args.repeats}, "
          f"{os.cpu_count()} CPUs, BLAS threads {threads}")
    print(f"load average {os.getloadavg()[0]:.1f}; times are wall ms, CPU ms of this process in brackets")
    print("old = the paper's Eros and eq. 1 (focus paper); new = the product's default (moves, focus quick: guided pages);")
    print("passes = search+1 / pass, the figure the target (<= 2.5 passes) is about; the pass is timed next to")
    print("each press (load changes by the second here); CPU passes: the same ratio in CPU time of this process")
    print("search+1 is the press cold (nothing computed ahead). 'prepared': the same press on a twin session after")
    print("prepare_search(), which the editor runs on a worker while the page is on screen; 'prepare ms' is that")
    print("call's own time (not part of the press). The two presses give the same page (checked).")
    print(f"{'Sim/focus':>12} {'segments':>9} {'pass ms':>7} {'session ms':>10} {'first page ms':>15} {'search+1 ms':>15}"
          f" {'passes':>6} {'CPU passes':>10} {'search+2 ms':>15}"
          f" {'restore ms':>10} {'copy ms':>8} {'features MB':>11} {'B/segment':>9} {'session MB':>10} {'B/segment':>9}"
          f" {'prepare ms':>10} {'prepared search+1 ms':>20} {'passes':>6} {'CPU passes':>10}")
    for measure, focus in (("eros", "paper"), ("moves", "quick")):
      for n in args.sizes:
        r = bench(n, args.repeats, measure, focus)
        cols = [f"{r[w]:.1f} ({r['cpu_' + w]:.1f})" for w in ("first", "one", "two")]
        name = f"{measure}/{focus}"
        print(f"{name:>12} {r['n']:>9} {r['plain']:>7.1f} {r['build']:>10.1f} {cols[0]:>15} {cols[1]:>15}"
              f" {r['one'] / r['plain']:>6.1f} {r['cpu_one'] / max(r['cpu_plain'], 1e-9):>10.1f} {cols[2]:>15}"
              f" {r['replay']:>10.1f} {r['copied']:>8.1f}"
              f" {r['feat_mb']:>11.1f} {r['feat_per_seg']:>9.0f} {r['session_mb']:>10.2f} {r['session_per_seg']:>9.0f}"
              f" {r['prep']:>10.1f} {r['prepped']:>10.1f} ({r['cpu_prepped']:.1f}){'':>3} {r['prepped'] / r['plain']:>6.1f}"
              f" {r['cpu_prepped'] / max(r['cpu_plain'], 1e-9):>10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
