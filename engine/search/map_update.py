"""New takes on a stored move map: the neighbour lists grown, the new points
placed and then refined with the old points whose lists they enter
(:mod:`engine.search.move_map`; docs/decisions/039).

The map's last step (:mod:`engine.search.map_refine`) needs every row's
``MAP_NEIGHBOURS`` nearest moves, the old rows' included: a new move enters an
old move's list and pushes its 10th out, and the old point's hits are counted
against its new list. The lists of a whole layout cost as much as the t-SNE
(180 s of CPU at 100,000 segments), so they are stored with the map, in map
order, with the library revision they were made for, and *grown* here:

1. **Carried over.** The old lists, re-indexed to the library's rows; a move
   gone (its take removed or cut again) leaves a hole (``-1``).
2. **Candidates** for the new rows and the rows with a hole: their
   ``CANDIDATES`` best moves among the whole library by the plain cosine,
   ranked by the exact ``Sim``
   (:func:`engine.search.map_neighbours.ranked_candidates`). Every pair weighed
   is offered to *both* its rows (``Sim`` is symmetric): an old row takes a new
   move in when it is nearer than its 10th
   (:func:`engine.search.map_neighbours.offered_neighbours`).
3. **Joins** (NN-descent's local join, Dong, Moses and Li 2011, incremental):
   the rows whose lists changed in the last round weigh their listed moves'
   lists and the rows that list them (forward and reverse heads,
   :func:`engine.search.map_neighbours.join_candidates`), each pair again
   offered both ways; up to ``JOIN_ROUNDS`` rounds, until no list changes.
   Only the changed rows are read: the rest of the library's lists stand.

Then the new points are placed (openTSNE's ``transform`` against the old
points, :func:`engine.search.move_map.place_new`) and the last step is run with
every point held except the new ones and the old ones whose lists changed
(``refined_layout(..., held=...)``). An old point moves only when its own list
changed, and then only beside the moves it lists: the map a creator knows stays
where it was (docs/decisions/039 measures how far it moves).
"""
from __future__ import annotations

import numpy as np

from engine.progress import NULL, Progress
from engine.search.map_neighbours import (CANDIDATES, JOIN_ROUNDS, JOIN_WIDTH, MAP_NEIGHBOURS, join_candidates,
                                          offered_neighbours, ranked_candidates, reverse_heads)
from engine.search.map_refine import refined_layout
from engine.search.similarity import pair_similarity

OLD_REACH = 0.05  # an old point moves at most this share of the map's size (docs/decisions/039)
_PAIRS = 1 << 21  # (row, move) pairs weighed at once in a join: about 60 MB


def carried_lists(lists, sims, at, k: int = MAP_NEIGHBOURS) -> tuple[np.ndarray, np.ndarray]:
    """The old map's lists ``lists, sims (M, k')`` (map positions) on the library's rows:
    ``at (N,)`` each row's old map position (``-1``: new). ``(idx (N, k) int64 rows, sim
    (N, k) float32)``, nearest first; new rows and moves gone are holes (``-1``, ``-inf``)."""
    at = np.asarray(at, dtype=np.int64)
    N, kept = len(at), np.flatnonzero(at >= 0)
    row_of = np.full(len(lists), -1, dtype=np.int64)
    row_of[at[kept]] = kept
    idx = np.full((N, k), -1, dtype=np.int64)
    sim = np.full((N, k), -np.inf, dtype=np.float32)
    w = min(k, lists.shape[1])
    moved = row_of[np.asarray(lists, dtype=np.int64)[at[kept], :w]]
    idx[kept, :w] = moved
    sim[kept, :w] = np.where(moved >= 0, np.asarray(sims, dtype=np.float32)[at[kept], :w], -np.inf)
    order = np.argsort(-sim, axis=1, kind="stable")  # holes last: a row's k-th is ``sim[:, -1]``
    return np.take_along_axis(idx, order, axis=1), np.take_along_axis(sim, order, axis=1)


def grown_neighbours(feats, idx, sim, *, progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lists ``idx, sim (N, k)`` with holes (:func:`carried_lists`) filled and every row's
    list updated with the moves that came in (the module docstring): ``(idx, sim,
    changed (N,) bool)``, ``changed`` the rows whose list is not what it was."""
    progress = progress or NULL
    N, k = idx.shape
    start = idx
    open_rows = np.flatnonzero((idx < 0).any(axis=1))
    if N <= 1 or not len(open_rows):
        return idx, sim, np.zeros(N, dtype=bool)
    cand, cs = ranked_candidates(feats, open_rows, np.arange(N), max(CANDIDATES, 2 * k), progress=progress.sub(0, 0.6))
    rows = np.broadcast_to(open_rows[:, None], cand.shape)
    idx, sim, active = _offered_both_ways(idx, sim, rows, cand, cs)
    for n in range(JOIN_ROUNDS):
        progress.check()
        if not active.any():
            break
        idx, sim, active = _joined(feats, idx, sim, np.flatnonzero(active))
        progress.update(0.6 + 0.4 * (n + 1) / JOIN_ROUNDS)
    changed = (np.sort(idx, axis=1) != np.sort(start, axis=1)).any(axis=1)
    return idx, sim, changed


def _offered_both_ways(idx, sim, rows, cand, cs):
    """Each weighed pair ``(rows, cand)`` with its ``Sim`` offered to both its rows."""
    ok = cand >= 0
    to = np.concatenate([rows[ok], cand[ok]])
    of = np.concatenate([cand[ok], rows[ok]])
    s = np.concatenate([cs[ok], cs[ok]])
    return offered_neighbours(idx, sim, to, of, s)


def _joined(feats, idx, sim, rows):
    """One incremental join over ``rows``; ``(idx, sim, changed)``."""
    rev = reverse_heads(idx, JOIN_WIDTH)
    changed = np.zeros(len(idx), dtype=bool)
    width = idx.shape[1] + 2 * (JOIN_WIDTH ** 2 + JOIN_WIDTH)
    step = max(1, _PAIRS // width)
    for a in range(0, len(rows), step):
        r = rows[a:a + step]
        cand = np.sort(join_candidates(idx, rev, r, JOIN_WIDTH), axis=1)
        repeat = np.zeros(cand.shape, dtype=bool)
        repeat[:, 1:] = cand[:, 1:] == cand[:, :-1]
        keep = ~repeat & (cand >= 0) & (cand != r[:, None])
        q = np.broadcast_to(r[:, None], cand.shape)[keep]
        c = cand[keep]
        idx, sim, now = _offered_both_ways(idx, sim, q, c, pair_similarity(feats, q, c))
        changed |= now
    return idx, sim, changed


def refined_update(feats, xy, at, lists, sims, *, seed: int = 0,
                   progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A map whose rows sit at ``xy (N, 2)`` (old points where they were, new ones
    placed), ``at (N,)`` each row's old map position (``-1``: new), ``lists, sims``
    the old map's lists: ``(xy (N, 2) float32, idx (N, k), sim (N, k), moved (N,) bool)``,
    the lists grown and the new points and the old ones whose lists changed refined,
    ``moved`` the points that were free to move."""
    progress = progress or NULL
    idx, sim = carried_lists(lists, sims, at)
    idx, sim, changed = grown_neighbours(feats, idx, sim, progress=progress.sub(0, 0.6))
    free = changed | (np.asarray(at) < 0)
    if (idx < 0).any():  # a library smaller than a list: nothing to refine against
        return np.asarray(xy, dtype=np.float32), idx, sim, np.zeros(len(idx), dtype=bool)
    xy = np.asarray(xy, dtype=np.float64)
    reach = np.where(np.asarray(at) < 0, np.inf, OLD_REACH * np.ptp(xy, axis=0).max())
    out = refined_layout(xy, idx, seed=seed, held=~free, reach=reach, progress=progress.sub(0.6, 1.0))
    return out.astype(np.float32), idx, sim, free
