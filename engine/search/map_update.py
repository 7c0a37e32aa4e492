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

Then the new points are placed *from their grown lists*
(:func:`placed_from_lists`): each beside the weighted medoid of the listed moves
already on the map (the one with the least sum of distances to the others,
weights ``exp(−(d − d₁)/h)``, ``d = −log Sim``, ``h`` the gap from the nearest to the
3rd: a list that spans two groups lands in the larger, not between them, where a
mean would), new moves listing only new moves placed once those are; and the last
step is run with every point held except the new ones and the old ones whose
lists changed (``refined_layout(..., held=...)``). An old point moves only when
its own list changed, and then only beside the moves it lists: the map a creator
knows stays where it was (docs/decisions/039 measures how far it moves).

The placement reads nothing but the lists the update grows anyway: no second
search for the new rows' nearest old moves and no t-SNE gradient against the
old map (openTSNE's ``transform``, which :func:`engine.search.move_map.place_new`
still runs for a map stored without lists). The last step, which places by the
map's own hits, does the rest: on the shared library the new takes keep what they
kept placed by the transform (last 5 % of its takes 0.408 against 0.404, 20 %
0.444 against 0.456, half of them at random 0.445 / 0.458 / 0.499 against
0.440 / 0.452 / 0.489; a varied 20,000, 5 % added: 0.624 against 0.617), and the
update no longer pays for a search and a t-SNE of its own (at 20,000: 12.8 CPU s
against 20.6, 4 % of a layout; docs/decisions/045).
"""
from __future__ import annotations

import numpy as np

from engine.progress import NULL, Progress
from engine.search.map_neighbours import (CANDIDATES, JOIN_ROUNDS, JOIN_WIDTH, MAP_NEIGHBOURS, join_candidates,
                                          offered_neighbours, ranked_candidates, reverse_heads)
from engine.search.map_refine import refined_layout
from engine.search.similarity import pair_similarity

OLD_REACH = 0.05  # an old point moves at most this share of the map's size (docs/decisions/039)
SPREAD = 0.5  # a placed point's random step, in the old map's median nearest distances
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


def placed_from_lists(feats, xy, idx, sim, new, *, seed: int = 0) -> np.ndarray:
    """``xy (N, 2)`` with the ``new (N,) bool`` rows placed from their lists ``idx, sim
    (N, k)`` (``-1``: a hole): each beside the weighted medoid of its listed moves
    already placed (the module docstring), in rounds until every new row is; a new
    row whose list reaches no old move (a group of new moves that list only each
    other) by the medoid of its ``k`` nearest old moves. Each then a random step of
    ``SPREAD`` times the old map's median nearest distance, so that moves placed by
    the same medoid do not sit on one spot. ``(N, 2) float64``; the old rows as they were."""
    xy = np.array(xy, dtype=np.float64)
    new = np.asarray(new, dtype=bool)
    placed = ~new
    old = np.flatnonzero(placed)
    if not new.any() or not len(old):
        return xy
    todo = np.flatnonzero(new)
    nb, w = idx[todo], list_weights(idx[todo], sim[todo])
    while len(todo):
        on = w * placed[np.maximum(nb, 0)]
        go = on.sum(axis=1) > 0
        if not go.any():  # what is left lists no placed move: its nearest old moves
            nb, s = ranked_candidates(feats, todo, old, idx.shape[1])
            w = on = list_weights(nb, s)
            go = np.ones(len(todo), dtype=bool)
        xy[todo[go]] = _medoids(xy[np.maximum(nb[go], 0)], on[go])
        placed[todo[go]] = True
        todo, nb, w = todo[~go], nb[~go], w[~go]
    if len(old) > 1:
        from scipy.spatial import cKDTree

        gap = np.median(cKDTree(xy[old]).query(xy[old], 2)[0][:, 1])
        xy[new] += SPREAD * gap * np.random.default_rng(seed).normal(size=(int(new.sum()), 2))
    return xy


def _medoids(pos, w) -> np.ndarray:
    """``(n, 2)``: of each row's points ``pos (n, k, 2)`` with weights ``w (n, k)`` (0:
    not one of them), the one with the least weighted sum of distances to the others."""
    gaps = np.linalg.norm(pos[:, :, None] - pos[:, None, :], axis=-1)  # (n, k, k)
    cost = np.where(w > 0, (gaps * w[:, None, :]).sum(axis=-1), np.inf)
    return pos[np.arange(len(pos)), cost.argmin(axis=1)]


def list_weights(nb, sim) -> np.ndarray:
    """``(n, k)`` weights ``exp(−(d − d₁)/h)`` of listed moves ``nb`` (``-1``: none, weight 0) by their
    ``sim (n, k)``, nearest first: ``d = −log Sim``, ``h`` the gap from the nearest to the 3rd."""
    d = -np.log(np.maximum(np.where(nb >= 0, sim, 1e-12).astype(np.float64), 1e-12))
    third = d[:, min(2, d.shape[1] - 1)]
    return np.exp(-(d - d[:, :1]) / np.maximum(third - d[:, 0], 1e-3)[:, None]) * (nb >= 0)


def refined_update(feats, xy, at, lists, sims, *, seed: int = 0,
                   progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A map whose old rows sit at ``xy (N, 2)`` (the new rows' values are not read),
    ``at (N,)`` each row's old map position (``-1``: new), ``lists, sims`` the old
    map's lists: ``(xy (N, 2) float32, idx (N, k), sim (N, k), moved (N,) bool)``, the
    lists grown, the new points placed from them (:func:`placed_from_lists`) and
    refined with the old ones whose lists changed, ``moved`` the points that were
    free to move."""
    progress = progress or NULL
    new = np.asarray(at) < 0
    idx, sim = carried_lists(lists, sims, at)
    idx, sim, changed = grown_neighbours(feats, idx, sim, progress=progress.sub(0, 0.6))
    xy = placed_from_lists(feats, xy, idx, sim, new, seed=seed)
    free = changed | new
    if (idx < 0).any():  # a library smaller than a list: nothing to refine against
        return xy.astype(np.float32), idx, sim, np.zeros(len(idx), dtype=bool)
    reach = np.where(np.asarray(at) < 0, np.inf, OLD_REACH * np.ptp(xy, axis=0).max())
    out = refined_layout(xy, idx, seed=seed, held=~free, reach=reach, progress=progress.sub(0.6, 1.0))
    return out.astype(np.float32), idx, sim, free
