"""Generation speed and the successor table's optimality cost (SPEC §5.3; issue 5 targets).

Prints, for synthetic libraries of 1,000 / 10,000 / 100,000 segments:
- the successor-table build time (k best successors per segment; target < 2 min at 100k),
- plan time for a 3-minute song (90 bars at 120 BPM, two bars locked) once the
  table exists (targets: < 0.2 s at 10k, < 2 s at 100k),
and, on a mid-size library, the optimality loss of the table against the exact
dense programme, and the render time (time fitting + joins) of a 90-bar dance.

    python bench/bench_generate.py [--sizes 1000 10000 100000] [--k 64] [--mid 2000]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.dance import compose  # noqa: E402
from engine.dance import connect
from engine.library.features import LINK_WEIGHTS, N_LINKS  # noqa: E402


def synthetic_features(n: int, seed: int = 0, take_len: int = 24):
    """Segment end data like a real library's: poses clustered around a few hundred
    base poses, velocities random, takes of ``take_len`` consecutive segments."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(300, N_LINKS, 3))

    def poses(idx):
        p = centres[idx] + 0.6 * rng.normal(size=(len(idx), N_LINKS, 3))
        return (p / np.linalg.norm(p, axis=-1, keepdims=True)).astype(np.float32)

    first = poses(rng.integers(0, 300, n))
    last = poses(rng.integers(0, 300, n))
    next_row = np.arange(1, n + 1)
    next_row[take_len - 1::take_len] = -1
    next_row[-1] = -1
    return SimpleNamespace(first_dir=first, last_dir=last,
                           first_vel=rng.normal(size=(n, N_LINKS, 3)).astype(np.float32),
                           last_vel=rng.normal(size=(n, N_LINKS, 3)).astype(np.float32),
                           next_row=next_row, intensity_norm=rng.random(n))


def music(n_bars=90, seed=1):
    return np.random.default_rng(seed).random(n_bars)


def bench_size(n, k, dp_ks, repeats=3):
    feats = synthetic_features(n)
    t0, c0 = time.perf_counter(), time.process_time()
    table = connect.build_successor_table(feats, k, weights=LINK_WEIGHTS)
    t_table, c_table = time.perf_counter() - t0, time.process_time() - c0
    print(f"N={n:>7,d}  successor table (k={k}) built in {t_table:7.2f} s wall, {c_table:7.2f} s CPU; "
          f"generate() uses {compose.dp_successors(n, k)} successors per segment at this size", flush=True)
    m = music()
    locked = {10: 5, 60: n // 2}
    for dk in dp_ks:
        t0 = time.perf_counter()
        graph = connect.SuccessorGraph(*table, k=dk)
        t_graph = time.perf_counter() - t0
        times, cpus = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            rows, cost = compose.solve_path(feats, m, locked, music_weight=compose.DEFAULT_MUSIC_WEIGHT,
                                            successors=graph, weights=LINK_WEIGHTS)
            times.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        print(f"N={n:>7,d}  plan 90 bars, 2 locked, {dk} successors each: wall best {min(times):.3f} s "
              f"(median {np.median(times):.3f}), CPU best {min(cpus):.3f} s; edge index {t_graph:.2f} s "
              f"once per library; cost {cost:.4f}", flush=True)


def bench_loss(n, ks, n_bars=90, k_table=64):
    feats = synthetic_features(n, seed=7)
    m = music(n_bars, seed=3)
    t0 = time.perf_counter()
    dense = connect.join_cost(feats, weights=LINK_WEIGHTS)
    t_dense = time.perf_counter() - t0
    table = connect.build_successor_table(feats, k_table, weights=LINK_WEIGHTS)
    for lam in (0.0, compose.DEFAULT_MUSIC_WEIGHT):
        for locked in ({}, {20: 3, 21: n - 5, 70: 11}):
            t0 = time.perf_counter()
            _, exact = compose.solve_path(feats, m, locked, music_weight=lam, dense_cost=dense, weights=LINK_WEIGHTS)
            t_exact = time.perf_counter() - t0
            line = [f"N={n:,d} λ={lam} locked={len(locked)}: exact {exact:.4f} ({t_exact + t_dense:.1f} s)"]
            for k in ks:
                _, c = compose.solve_path(feats, m, locked, music_weight=lam,
                                          successors=connect.SuccessorGraph(*table, k=k), weights=LINK_WEIGHTS)
                line.append(f"k={k}: +{100 * (c - exact) / exact:.3f}%")
            print("optimality loss  " + "  ".join(line), flush=True)
    # Recall of the candidate filter: share of the true k best successors the table holds.
    true = np.argsort(dense, axis=1)[:, :k_table]
    hit = np.mean([len(set(true[i]) & set(table[0][i])) / k_table for i in range(n)])
    worst = np.mean(table[1][:, -1] / np.sort(dense, axis=1)[:, k_table - 1])
    print(f"table recall: {100 * hit:.1f}% of the exact {k_table} best successors "
          f"(mean k-th cost / exact k-th cost = {worst:.4f})", flush=True)


def bench_render(n_bars=90, fps=30):
    import tempfile

    from engine.library.store import Library

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_compose import dance_take, fake_song  # generated takes and a 120 BPM grid

    with tempfile.TemporaryDirectory() as d:
        lib = Library.open(Path(d) / "lib.sqlite")
        for seed in range(6):
            lib.add_take(dance_take(seed, seconds=30.0), f"take{seed}.bvh", bpm=120.0, first_beat=0.0)
        song = fake_song(n_bars=n_bars, bpm=120.0)
        t0 = time.perf_counter()
        p = compose.plan(lib, song, {})
        t1 = time.perf_counter()
        dance = compose.render(lib, song, p, fps=fps)
        t2 = time.perf_counter()
        print(f"render: {n_bars} bars, {dance.motion.n_frames} frames at {fps} fps from a {len(lib)}-segment "
              f"library: plan {t1 - t0:.3f} s, render {t2 - t1:.3f} s", flush=True)
        lib.close()


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[1000, 10000, 100000])
    ap.add_argument("--k", type=int, default=connect.DEFAULT_K)
    ap.add_argument("--mid", type=int, default=2000, help="library size for the optimality-loss check (0: skip)")
    ap.add_argument("--dp-k", type=int, nargs="*", default=[16, 32, 64],
                    help="successors per segment the path may use (first columns of the table)")
    ap.add_argument("--no-render", action="store_true")
    args = ap.parse_args(argv)
    for n in args.sizes:
        bench_size(n, args.k, args.dp_k)
    if args.mid:
        bench_loss(args.mid, [8, 16, 32, 64])
    if not args.no_render:
        bench_render()


if __name__ == "__main__":
    main()
