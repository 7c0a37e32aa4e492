"""Each segment's nearest moves under the "moves" ``Sim``, for the move map (:mod:`engine.search.move_map`).

The map is laid out from every segment's nearest moves, and measured by how many of
its ``MAP_NEIGHBOURS`` nearest stay nearest on the plane. Exact lists would cost
a pass over the library per six segments (N² shifted cosines: 16,700 passes at
100,000 segments); instead:

1. *Candidates* by the plain cosine of the signatures (no time shift), on their
   first ``PROJECTION_DIM`` principal axes: one matrix product per block of
   rows, the ``CANDIDATES`` best kept per row.
2. *Re-ranked* by the exact ``Sim`` of each (row, candidate) pair
   (:func:`engine.search.similarity.pair_similarity`), the best ``k`` kept.
3. *Joined* (the local join of NN-descent, Dong, Moses and Li 2011), when the
   lists are the whole library's among itself: up to ``JOIN_ROUNDS`` times, each
   row's list is re-ranked by the exact ``Sim`` together with its ``JOIN_WIDTH``
   nearest moves' own ``JOIN_WIDTH`` nearest and with the rows that list it among
   their ``JOIN_WIDTH`` nearest (the *reverse* lists) and theirs (a neighbour's
   neighbour is likely a neighbour); the joins stop once a round changes fewer
   than ``JOIN_SETTLED`` of the lists' entries.

``Sim`` is the best cosine over shifts of up to ½ beat, and the unshifted
cosine is its largest term for most near pairs, so the true nearest moves are
usually among the candidates, but not always: moves much alike once shifted
(the bench's variations are shifted by up to ¼ beat) fall out. Share of the
exact 10 nearest found (``bench/bench_move_map.py``'s libraries, 300 rows;
docs/decisions/024): the 40 candidates alone 0.94 on the shared library, 0.84
at 20,000 segments, 0.55 at 100,000. Forward joins only (session 19): two rounds
0.98, 0.99 and 0.82 (five rounds 0.88 at 100,000: they stall, a move's true
neighbours listing it while it does not list them). With the reverse lists:
0.99 on the shared library, 0.998 at 20,000 (three rounds, then settled), and
0.77, 0.90, 0.956, 0.969, 0.973 after one to five rounds at 100,000, each round
10–17 s of CPU there (the candidates: 100 s).

:func:`exact_neighbours` gives the exact lists of a few query rows (one pass
over the library per six queries): what the measure of a layout is taken against.
"""
from __future__ import annotations

import numpy as np

from engine.progress import NULL, Progress
from engine.search.similarity import pair_similarity, similarity_rows

MAP_NEIGHBOURS = 10  # the neighbours a layout keeps near, and is measured on
CANDIDATES = 40  # plain-cosine candidates per row (at least 2k), re-ranked by Sim
PROJECTION_DIM = 64  # principal axes the candidate search runs on
JOIN_ROUNDS, JOIN_WIDTH = 5, 10  # neighbour-of-neighbour joins at most, and the list heads each one reads
JOIN_SETTLED = 0.005  # joins stop once a round changes fewer than this share of the lists' entries
_BLOCK = 256  # rows per candidate block: (256 × N) float32 and its int64 ranks, 300 MB at 100,000


def projected_signatures(traj, dim: int = PROJECTION_DIM, basis=None):
    """``(Y (N, dim) float32, basis (432, dim) float32)``: the signatures on their
    first ``dim`` principal axes through the origin (the cosine is about the
    origin, not the mean). ``basis`` given: the same projection (new takes
    placed on an old map)."""
    T = np.asarray(traj, dtype=np.float32)
    if basis is None:
        step = max(1, len(T) // 20000)  # 20,000 rows decide the axes
        sample = T[::step].astype(np.float64)
        _, _, vt = np.linalg.svd(sample, full_matrices=False)
        basis = np.ascontiguousarray(vt[:min(dim, vt.shape[0])].T, dtype=np.float32)
    return T @ basis, basis


def sim_neighbours(feats, k: int = MAP_NEIGHBOURS, *, rows=None, among=None,
                   progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each of ``rows`` (default all)'s ``k`` nearest moves among ``among``
    (default all; itself excluded): ``(idx (n, k) int64 library rows, sim (n, k)
    float32)``, nearest first, by the steps of the module docstring (the joins
    only for the whole library among itself)."""
    progress = progress or NULL
    if rows is None and among is None and len(feats.traj) > k + 1 and JOIN_ROUNDS:
        idx, sim = sim_neighbours(feats, k, rows=np.arange(len(feats.traj)), progress=progress.sub(0.0, 0.6))
        for n in range(JOIN_ROUNDS):
            progress.check()
            before = idx
            idx, sim = joined_neighbours(feats, idx, sim)
            progress.update(0.6 + 0.4 * (n + 1) / JOIN_ROUNDS)
            if _changed(before, idx) < JOIN_SETTLED:
                break
        return idx, sim
    N = len(feats.traj)
    rows = np.arange(N) if rows is None else np.asarray(rows, dtype=np.int64)
    among = np.arange(N) if among is None else np.asarray(among, dtype=np.int64)
    cand, s = ranked_candidates(feats, rows, among, max(CANDIDATES, 2 * k), progress=progress)
    return cand[:, :min(k, cand.shape[1])], s[:, :min(k, cand.shape[1])]


def ranked_candidates(feats, rows, among, count: int = CANDIDATES, *,
                      progress: Progress | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each of ``rows``' ``count`` best moves among ``among`` by the plain cosine of the
    projected signatures (itself excluded), ranked by the exact ``Sim``: ``(idx (n, c)
    int64 library rows, sim (n, c) float32)``, ``c = min(count, len(among) − 1)``, best first."""
    progress = progress or NULL
    rows, among = np.asarray(rows, dtype=np.int64), np.asarray(among, dtype=np.int64)
    Y, _ = projected_signatures(feats.traj)
    Ya = np.ascontiguousarray(Y[among])
    c = max(min(count, len(among) - 1), 0)
    idx = np.zeros((len(rows), c), dtype=np.int64)
    sim = np.zeros((len(rows), c), dtype=np.float32)
    if c == 0:
        return idx, sim
    for a in range(0, len(rows), _BLOCK):
        progress.check()
        b = min(len(rows), a + _BLOCK)
        block = Y[rows[a:b]] @ Ya.T  # (m, M) plain cosines (of the projections)
        block[rows[a:b, None] == among[None, :]] = -np.inf  # not itself
        cand = np.argpartition(-block, c - 1, axis=1)[:, :c]  # (m, c) positions in ``among``
        q = np.repeat(rows[a:b], c)
        s = pair_similarity(feats, q, among[cand.reshape(-1)]).reshape(b - a, c)
        best = np.argsort(-s, axis=1, kind="stable")
        idx[a:b] = among[np.take_along_axis(cand, best, axis=1)]
        sim[a:b] = np.take_along_axis(s, best, axis=1)
        progress.update(b / len(rows))
    return idx, sim


def reverse_heads(idx, width: int = JOIN_WIDTH) -> np.ndarray:
    """``(N, width) int64``: for each row, up to ``width`` rows that have it among
    the first ``width`` of their lists ``idx (N, k)`` (lowest rows first), ``-1`` padded."""
    N = len(idx)
    w = min(width, idx.shape[1])
    src = np.repeat(np.arange(N), w)
    dst = idx[:, :w].ravel()
    src, dst = src[dst >= 0], dst[dst >= 0]  # a move gone (``-1``) lists no one
    order = np.argsort(dst, kind="stable")
    src, dst = src[order], dst[order]
    pos = np.arange(len(dst)) - np.searchsorted(dst, np.arange(N))[dst]
    keep = pos < width
    out = np.full((N, width), -1, dtype=np.int64)
    out[dst[keep], pos[keep]] = src[keep]
    return out


def _changed(before, after) -> float:
    """The share of list entries of ``after`` not in the same row of ``before``."""
    new = ~(after[:, :, None] == before[:, None, :]).any(axis=2)
    return float(new.mean())


def join_candidates(idx, rev, rows, width: int = JOIN_WIDTH) -> np.ndarray:
    """``(n, k + 2(w² + w))`` the moves a local join weighs for ``rows``: their lists
    ``idx (N, k)``, their first ``w`` listed moves' first ``w``, the rows that list
    them (``rev``, :func:`reverse_heads`) and those rows' first ``w`` (``-1``: none;
    entries of ``idx`` may be ``-1`` too, a move gone)."""
    rows = np.asarray(rows, dtype=np.int64)
    w = min(width, idx.shape[1])
    own, r = idx[rows], rev[rows]

    def heads(of):
        return np.where(of[..., None] >= 0, idx[np.maximum(of, 0), :w], -1).reshape(len(rows), -1)

    return np.concatenate([own, heads(own[:, :w]), r, heads(r)], axis=1)


def joined_neighbours(feats, idx, sim, width: int = JOIN_WIDTH) -> tuple[np.ndarray, np.ndarray]:
    """One local join: each row's list ``idx (N, k)`` (with ``sim``) re-ranked together
    with its ``width`` nearest moves' ``width`` nearest, and with the rows that list
    it among their ``width`` nearest (:func:`reverse_heads`) and their ``width``
    nearest, by the exact ``Sim``; the best ``k`` kept, nearest first (ties to the lower row)."""
    N, k = idx.shape
    w = min(width, k)
    rev = reverse_heads(idx, w)
    out_idx, out_sim = np.empty_like(idx), np.empty_like(sim)
    step = max(1, (1 << 21) // (k + 2 * (w * w + w)))  # rows per block: ~2 million candidate pairs
    for a in range(0, N, step):
        b = min(N, a + step)
        cand = join_candidates(idx, rev, np.arange(a, b), w)
        cs = np.concatenate([sim[a:b], np.full((b - a, cand.shape[1] - k), -1.0, np.float32)], axis=1)
        # each candidate once (its own list's Sim kept), itself and the padding left out
        order = np.argsort(cand, axis=1, kind="stable")
        cand = np.take_along_axis(cand, order, axis=1)
        cs = np.take_along_axis(cs, order, axis=1)
        repeat = np.zeros(cand.shape, dtype=bool)
        repeat[:, 1:] = cand[:, 1:] == cand[:, :-1]
        repeat |= (cand == np.arange(a, b)[:, None]) | (cand < 0)
        todo = ~repeat & (cs < 0)
        q = np.broadcast_to(np.arange(a, b)[:, None], cand.shape)
        cs[todo] = pair_similarity(feats, q[todo], cand[todo])
        cs[repeat] = -np.inf
        best = np.lexsort((cand, -cs), axis=1)[:, :k]
        out_idx[a:b] = np.take_along_axis(cand, best, axis=1)
        out_sim[a:b] = np.take_along_axis(cs, best, axis=1)
    return out_idx, out_sim


def offered_neighbours(idx, sim, to, cand, cand_sim) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lists ``idx, sim (N, k)`` (``-1`` / ``-inf``: an empty place) with the moves
    ``cand`` offered to the rows ``to`` (pairs, their ``Sim`` ``cand_sim``) taken in
    where they are nearer than a row's ``k``-th: ``(idx, sim, changed (N,) bool)``,
    nearest first (ties to the lower row), each move once, never the row itself."""
    N, k = idx.shape
    to, cand = np.asarray(to, dtype=np.int64).ravel(), np.asarray(cand, dtype=np.int64).ravel()
    cs = np.asarray(cand_sim, dtype=np.float32).ravel()
    ok = (cand >= 0) & (cand != to) & (cs > sim[np.maximum(to, 0), -1])
    to, cand, cs = to[ok], cand[ok], cs[ok]
    idx, sim = idx.copy(), sim.copy()
    changed = np.zeros(N, dtype=bool)
    if not len(to):
        return idx, sim, changed
    pair = to * N + cand
    by_pair = np.lexsort((-cs, pair))
    once = by_pair[np.r_[True, pair[by_pair][1:] != pair[by_pair][:-1]]]  # a move offered twice: its best Sim
    to, cand, cs = to[once], cand[once], cs[once]
    order = np.lexsort((cand, -cs, to))  # by row, best first
    to, cand, cs = to[order], cand[order], cs[order]
    rows, first = np.unique(to, return_index=True)
    rank = np.arange(len(to)) - np.repeat(first, np.diff(np.append(first, len(to))))
    keep = rank < k  # a row takes at most k of the offers (its best)
    slot = np.searchsorted(rows, to[keep])
    offer_idx = np.full((len(rows), k), -1, dtype=np.int64)
    offer_sim = np.full((len(rows), k), -np.inf, dtype=np.float32)
    offer_idx[slot, rank[keep]], offer_sim[slot, rank[keep]] = cand[keep], cs[keep]
    both = np.concatenate([idx[rows], offer_idx], axis=1)
    both_sim = np.concatenate([sim[rows], offer_sim], axis=1)
    by_move = np.lexsort((-both_sim, both), axis=1)  # each move once: its best Sim first
    both = np.take_along_axis(both, by_move, axis=1)
    both_sim = np.take_along_axis(both_sim, by_move, axis=1)
    repeat = np.zeros(both.shape, dtype=bool)
    repeat[:, 1:] = (both[:, 1:] == both[:, :-1]) & (both[:, 1:] >= 0)
    both_sim[repeat] = -np.inf
    both[repeat] = -1
    best = np.lexsort((np.where(both < 0, N, both), -both_sim), axis=1)[:, :k]
    new_idx, new_sim = np.take_along_axis(both, best, axis=1), np.take_along_axis(both_sim, best, axis=1)
    changed[rows] = (new_idx != idx[rows]).any(axis=1)
    idx[rows], sim[rows] = new_idx, new_sim
    return idx, sim, changed


def exact_neighbours(feats, rows, k: int = MAP_NEIGHBOURS) -> np.ndarray:
    """The exact ``k`` nearest moves under ``Sim`` of each of ``rows`` (itself
    excluded): ``(n, k) int64`` library rows, nearest first (ties to the lower row)."""
    rows = np.asarray(rows, dtype=np.int64)
    out = np.zeros((len(rows), k), dtype=np.int64)
    for a in range(0, len(rows), 6):
        cols = similarity_rows(feats, rows[a:a + 6], "moves")  # (N, ≤6), Sim(row, row) == 1
        for j, r in enumerate(rows[a:a + 6]):
            s = cols[:, j].copy()
            s[r] = -np.inf
            top = np.argpartition(-s, k - 1)[:k]
            out[a + j] = top[np.lexsort((top, -s[top]))]
    return out


def neighbour_agreement(xy, truth, rows, k: int = MAP_NEIGHBOURS) -> float:
    """The share of each query row's ``k`` nearest points on the plane (``xy
    (N, 2)``, itself excluded) that are among its ``k`` nearest moves ``truth
    (n, k)`` (:func:`exact_neighbours`), averaged over ``rows``: 1 for a map that
    keeps every neighbour, about ``k / N`` for a random one."""
    xy = np.asarray(xy, dtype=np.float64)
    hits = 0
    for r, t in zip(np.asarray(rows, dtype=np.int64), truth):
        d = ((xy - xy[r]) ** 2).sum(axis=1)
        d[r] = np.inf
        near = np.argpartition(d, k - 1)[:k]
        hits += len(set(near.tolist()) & set(t[:k].tolist()))
    return hits / (k * max(len(truth), 1))
