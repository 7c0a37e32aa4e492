"""The connectivity experiment (paper §4.2): high- against low-connectivity dances.

``connectivity_experiment(library, song, bars=4, start_bar=0, fps=30, seed=0)``
builds two ``bars``-bar dances on the song's first bars: one of different
segments chained for the highest connectivity S (the cheapest Σ C) and one for
the lowest (the largest Σ C), and returns the join figures of both,
``{"high": {...}, "low": {...}, "settings": {...}}``. Natural successors are
excluded from both (they would make the "high" dance plain unbroken mocap), so
the comparison is about joins between different moves. Both are rendered by
the product's own pipeline (time fitting, root alignment, 5 + 5 frame cubic
joins); the ``unsmoothed`` figures show the same joins without the cubic
rewrite. ``furitsuke experiment connectivity`` (``engine/cli/connectivity.py``)
prints them.
"""
from __future__ import annotations

import numpy as np

MAX_ROWS = 3000  # a larger library is sampled (seeded) for the dense N×N search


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
    from engine.dance import connect
    from engine.dance.compose import assemble, fit_segment
    from engine.dance.evaluate import dance_joins, join_figures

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
