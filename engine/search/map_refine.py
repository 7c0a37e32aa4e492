"""The move map's last step: points moved to where more of the map's ``k``
nearest points are among their ``k`` nearest moves (:mod:`engine.search.move_map`).

t-SNE keeps a point's neighbours near it, but not *the* ``k`` nearest: at 100,000
segments a t-SNE map keeps 0.44 of its own lists' 10 nearest among the map's
10 nearest, and on the shared library 0.47. This step raises exactly that
count, the map's *hits*: ``H = Σ_i |map_k(i) ∩ L_i|``, ``map_k(i)`` the ``k``
nearest points to ``i`` on the map, ``L_i`` its ``k`` nearest moves (the lists the
layout was made from).

**A move and what it changes.** Moving point ``p`` to ``x`` changes ``p``'s own
hits (its ``k`` nearest from ``x``), and the lists on the map of the points ``q``
it leaves or enters:

- ``p`` was among ``q``'s ``k`` nearest and ``|x − q|`` is beyond ``q``'s
  ``(k+1)``-th: ``p`` leaves, the ``(k+1)``-th comes in:
  ``−[p ∈ L_q] + [(k+1)-th ∈ L_q]``;
- ``p`` was not, and ``|x − q|`` is inside ``q``'s ``k``-th: ``p`` comes in, the
  ``k``-th leaves: ``[p ∈ L_q] − [k-th ∈ L_q]``.

The gain is exact (ties aside; every point ``p`` leaves is counted, and of those it
may enter, the ``NEAR`` nearest to ``x``: a point farther than that whose ``k``-th
reaches ``x`` is missed).

**Where a point may go.** Beside each of its ``k`` listed moves (twice, at a random
angle, ``JITTER`` and half of it times that move's own nearest distance on the map)
and at their mean: ``2k + 1`` places; the one with the largest gain is taken
when the gain is positive. A sweep visits every point once in a random order, in
``BATCHES`` batches (fewer when only some points may move: a batch is never
larger than ``N / BATCHES``), the gains of a batch's points are computed on the same map (two points of
a batch may move on each other's old view: the map's hits are counted after each
sweep, and a sweep that lowered them is undone). ``SWEEPS`` sweeps at most,
stopping when one moves fewer than ``SETTLED`` of the points.

Figures (docs/decisions/031; ``bench/bench_move_map.py``): see :mod:`engine.search.move_map`.
"""
from __future__ import annotations

import numpy as np

from engine.progress import NULL, Progress

SWEEPS = 6  # at most
SETTLED = 0.005  # a sweep moving fewer than this share of the points is the last
BATCHES = 20  # a sweep's points in this many batches, each weighed on the same map
CHUNK = 500  # points weighed at once (memory: about 30 kB a point)
NEAR = 30  # the points around a place whose lists a move there may enter
JITTER = 1.0  # a place beside a listed move: this many times that move's nearest distance on the map


def map_hits(xy, lists) -> np.ndarray:
    """``(N,) int``: for each point of ``xy (N, 2)``, how many of its ``k`` nearest
    points on the map are in its row of ``lists (N, k)``."""
    from scipy.spatial import cKDTree

    k = lists.shape[1]
    _, nn = cKDTree(xy).query(xy, k + 1)
    return (nn[:, 1:, None] == lists[:, None, :]).any(-1).sum(1)


def refined_layout(xy, lists, *, seed: int = 0, held=None, reach=None,
                   progress: Progress | None = None) -> np.ndarray:
    """``xy (N, 2)`` with points moved so that more of each point's ``k`` nearest on
    the map are among its ``lists (N, k)`` row (the module docstring):
    ``(N, 2) float64``. ``held (N,) bool``: points that stay where they are
    (the map's old points when new takes are placed); ``reach (N,)``: how far
    each point may end from where it starts (``inf``: anywhere)."""
    from scipy.spatial import cKDTree

    progress = progress or NULL
    xy = np.array(xy, dtype=np.float64)
    origin = xy.copy()
    reach = np.full(len(xy), np.inf) if reach is None else np.asarray(reach, dtype=np.float64)
    lists = np.asarray(lists, dtype=np.int64)
    N, k = lists.shape
    if N <= k + 2:
        return xy
    movable = np.arange(N) if held is None else np.flatnonzero(~np.asarray(held, dtype=bool))
    listed = Listed(lists)
    rng = np.random.default_rng(seed)
    # a batch as large as a whole map's (N / BATCHES points): a few free points take one map view a sweep
    batches = int(max(1, min(BATCHES, np.ceil(BATCHES * len(movable) / N))))
    total = map_hits(xy, lists).sum()
    for sweep in range(SWEEPS):
        before, moved = xy.copy(), 0
        for batch in np.array_split(rng.permutation(movable), batches):
            tree = cKDTree(xy)
            nd, nn = tree.query(xy, k + 2)
            view = MapView(xy, tree, nd[:, 1:], nn[:, 1:], listed)
            to = xy.copy()
            for a in range(0, len(batch), CHUNK):
                progress.check()
                P = batch[a:a + CHUNK]
                moved += _best_places(view, P, rng, to, origin[P], reach[P])
            xy = to
        now = map_hits(xy, lists).sum()
        if now < total:  # the batch's simultaneous moves undid more than they gained
            xy = before
            break
        total = now
        progress.update((sweep + 1) / SWEEPS)
        if moved < SETTLED * len(movable):
            break
    progress.update(1.0)
    return xy


class Listed:
    """``lists (N, k)`` asked "is ``j`` in ``L_q``?" for many pairs at once (sorted keys ``q·N + j``)."""

    def __init__(self, lists):
        self.lists = lists
        self.N = len(lists)
        self.keys = np.sort((np.arange(self.N)[:, None] * self.N + lists).ravel())

    def has(self, q, j) -> np.ndarray:
        key = np.asarray(q, dtype=np.int64) * self.N + j
        at = np.minimum(np.searchsorted(self.keys, key), len(self.keys) - 1)
        return self.keys[at] == key


class MapView:
    """One state of the map a batch's moves are weighed on: ``nd, nn (N, k + 1)``
    every point's ``k + 1`` nearest others."""

    def __init__(self, xy, tree, nd, nn, listed):
        self.xy, self.tree, self.nd, self.nn, self.listed = xy, tree, nd, nn, listed
        k = nn.shape[1] - 1
        rows = np.arange(len(xy))
        self.kth_in = listed.has(rows, nn[:, k - 1]).astype(np.int64)  # the k-th nearest on the map is listed
        self.next_in = listed.has(rows, nn[:, k]).astype(np.int64)  # the (k+1)-th is


def _best_places(view, P, rng, to, origin, reach) -> int:
    """Each point of ``P`` given its best place on the map ``view`` in ``to``, its gain
    weighed with the others where they are, among the places within ``reach (B,)``
    of ``origin (B, 2)``. Returns how many moved."""
    places = _places(view.xy, view.listed.lists[P], view.nd, rng)  # (B, C, 2)
    gain = move_gains(view, P, places)
    gain[np.linalg.norm(places - origin[:, None, :], axis=-1) > reach[:, None]] = 0  # out of reach: not taken
    best = gain.argmax(axis=1)
    go = gain[np.arange(len(P)), best] > 0
    to[P[go]] = places[np.flatnonzero(go), best[go]]
    return int(go.sum())


def move_gains(view, P, places) -> np.ndarray:
    """``(B, C) int``: how many more hits the map ``view`` has with point ``P[b]`` moved
    to ``places[b, c]`` (``(B, C, 2)``) and everything else where it is (the module docstring)."""
    xy, nd, nn, listed = view.xy, view.nd, view.nn, view.listed
    N, k = listed.lists.shape
    B, C = places.shape[:2]
    near = min(NEAR + 1, N)
    dd, qq = view.tree.query(places.reshape(-1, 2), near)
    dd, qq = dd.reshape(B, C, near), qq.reshape(B, C, near)
    p = np.broadcast_to(P[:, None, None], qq.shape)
    others = qq != p
    own_k = (others & (np.cumsum(others, axis=2) <= k))[:, :, :k + 1]  # p's k nearest from the place
    gain = (listed.has(p[:, :, :k + 1], qq[:, :, :k + 1]) & own_k).sum(-1)
    gain -= listed.has(P[:, None], nn[P, :k]).sum(1)[:, None]
    # the points whose k nearest hold p now: p leaves those it moves beyond the (k+1)-th of
    of_batch = np.full(N, -1, dtype=np.int64)
    of_batch[P] = np.arange(B)
    q, s = np.nonzero(of_batch[nn[:, :k]] >= 0)  # q holds P[b] in its slot s
    b = of_batch[nn[q, s]]
    leaves = np.linalg.norm(places[b] - xy[q][:, None, :], axis=-1) >= nd[q, k][:, None]  # (pairs, C)
    change = view.next_in[q] - listed.has(q, P[b])
    np.add.at(gain, b, leaves * change[:, None])
    # the points near the place that do not hold p: p enters those it comes inside the k-th of
    eb, ec, em = np.nonzero(others & (dd < nd[qq, k - 1]))
    q = qq[eb, ec, em]
    enters = ~(nn[q, :k] == P[eb][:, None]).any(-1)
    np.add.at(gain, (eb, ec), enters * (listed.has(q, P[eb]) - view.kth_in[q]))
    return gain


def _places(xy, own_lists, nd, rng) -> np.ndarray:
    """``(B, 2k + 1, 2)``: the places each of a batch may move to (the module docstring)."""
    B, k = own_lists.shape
    at = xy[own_lists]  # (B, k, 2)
    r = nd[own_lists, 0][..., None] * JITTER
    ang = rng.uniform(0, 2 * np.pi, size=(B, k, 2))
    a1 = at + r * np.stack([np.cos(ang[..., 0]), np.sin(ang[..., 0])], -1)
    a2 = at + 0.5 * r * np.stack([np.cos(ang[..., 1]), np.sin(ang[..., 1])], -1)
    return np.concatenate([a1, a2, at.mean(axis=1, keepdims=True)], axis=1)
