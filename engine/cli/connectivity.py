"""``furitsuke experiment connectivity --db LIB --song SONG [--json]`` (paper §4.2).

Builds two 4-bar dances on the song's first bars: one of 4 different segments
chained for the highest connectivity S (the cheapest Σ C) and one for the
lowest (the largest Σ C), and prints the join figures of both, ``{"high": {...}, "low":
{...}}``. Natural successors are excluded from both (they would make the
"high" dance plain unbroken mocap), so the comparison is about joins between
different moves. Both are rendered by the product's own pipeline (time
fitting, root alignment, 5 + 5 frame cubic joins); the ``unsmoothed`` figures
show the same joins without the cubic rewrite.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

MAX_ROWS = 3000  # a larger library is sampled (seeded) for the dense N×N search


def register(subparsers) -> None:
    p = subparsers.add_parser("connectivity", help="paper §4.2: high- vs low-connectivity 4-segment dances")
    p.add_argument("--db", required=True, metavar="LIB.sqlite")
    p.add_argument("--song", required=True, metavar="SONG")
    p.add_argument("--bars", type=int, default=4, help="segments per dance (default 4)")
    p.add_argument("--start-bar", type=int, default=0, help="first bar of the song to dance on")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def extreme_paths(cost: np.ndarray, n: int, beam: int = 4096):
    """The cheapest and the dearest chains of ``n`` distinct rows under ``cost (N, N)``.

    ``inf`` entries are forbidden joins. Beam search (the ``beam`` best partial
    chains per step), so each dance shows ``n`` different moves. Returns
    ``(best_rows, worst_rows)``.
    """
    N = len(cost)
    out = []
    for sign in (1.0, -1.0):
        c = np.where(np.isfinite(cost), sign * cost, np.inf)
        paths = np.arange(N)[:, None]
        acc = np.zeros(N)
        for _ in range(n - 1):
            tot = acc[:, None] + c[paths[:, -1]]  # (P, N)
            used = np.zeros_like(tot, dtype=bool)
            for j in range(paths.shape[1]):
                used[np.arange(len(paths)), paths[:, j]] = True
            tot[used] = np.inf
            flat = tot.ravel()
            keep = min(beam, int(np.isfinite(flat).sum()))
            if keep == 0:
                raise ValueError("the library is too small for a chain of distinct segments")
            idx = np.argpartition(flat, keep - 1)[:keep]
            p_idx, nxt = np.unravel_index(idx, tot.shape)
            paths = np.concatenate([paths[p_idx], nxt[:, None]], axis=1)
            acc = flat[idx]
        out.append([int(r) for r in paths[int(np.argmin(acc))]])
    return out[0], out[1]


def connectivity_experiment(library, song, *, bars=4, start_bar=0, fps=30.0, seed=0) -> dict:
    from .. import connect
    from ..compose import assemble, fit_segment
    from ..evaluate import dance_joins, join_figures

    n_bars = len(song.bar_beats)
    if bars < 2 or start_bar < 0 or start_bar + bars > n_bars:
        raise ValueError(f"bars {start_bar}..{start_bar + bars - 1} do not fit the song's {n_bars} bars")
    feats = library.features
    N = len(library)
    if N < 2:
        raise ValueError("the library needs at least 2 segments")
    rows = np.arange(N)
    if N > MAX_ROWS:
        rows = np.sort(np.random.default_rng(seed).choice(N, MAX_ROWS, replace=False))
    s = connect.join_similarity(feats, rows, rows)
    cost = connect.cost_from_similarity(s)
    cost[rows[:, None] == rows[None, :]] = np.inf
    nxt = np.asarray(feats.next_row)[rows]
    cost[nxt[:, None] == rows[None, :]] = np.inf  # no natural successors
    best, worst = extreme_paths(cost, bars)
    bar_beats = np.asarray(song.bar_beats[start_bar:start_bar + bars], dtype=np.float64)
    shift = bar_beats[0, 0]
    bb = bar_beats - shift + 0.5  # the little dance starts 0.5 s in, ends 0.5 s after its last bar
    duration = bb[-1, -1] + 0.5
    result = {}
    for name, path in (("high", best), ("low", worst)):
        ids = [int(library.ids[rows[i]]) for i in path]
        pieces = []
        for b, seg_id in enumerate(ids):
            m, beats = library.segment_motion(seg_id)
            pieces.append(fit_segment(m, beats, bb[b], fps))
        joins, refs = dance_joins(bb, fps)
        entry = {
            "segments": ids,
            "join_similarity": [float(s[path[i], path[i + 1]]) for i in range(bars - 1)],
            "join_cost": [float(cost[path[i], path[i + 1]]) for i in range(bars - 1)],
        }
        for smooth in (True, False):
            motion, _ = assemble(pieces, bb, duration, fps, smooth=smooth)
            fig = join_figures(motion.world_positions(), fps, joins, refs)
            fig.pop("joins")
            if smooth:
                entry.update(fig)
            else:
                entry["unsmoothed"] = fig
        result[name] = entry
    result["settings"] = {"bars": bars, "start_bar": start_bar, "fps": fps, "rows_searched": int(len(rows)),
                          "library_segments": int(N)}
    return result


def _run(args) -> int:
    from ..errors import InputError
    from ..library import Library
    from ..song import Song

    if not Path(args.db).is_file():
        raise InputError(args.db, "no such library file")
    song = Song.load(args.song)
    with Library.open(args.db) as lib:
        try:
            out = connectivity_experiment(lib, song, bars=args.bars, start_bar=args.start_bar, fps=args.fps,
                                          seed=args.seed)
        except ValueError as err:
            print(f"furitsuke experiment connectivity: error: {err}", file=sys.stderr)
            return 2
    if args.json:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    else:
        for name in ("high", "low"):
            e = out[name]
            print(f"{name:5s} segments {e['segments']}  mean C {np.mean(e['join_cost']):.3f}  "
                  f"accel ratio {e['join_accel_ratio']:.2f}  jerk ratio {e['join_jerk_ratio']:.2f}")
    return 0
