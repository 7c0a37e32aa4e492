"""Connectivity between segments (SPEC §5.2, paper eqs. 5–8) and the successor table.

For a join from segment A (its last frame ``i``) to segment B (its first frame
``j``), per link ``l`` with weights ``β_l`` summing to 1::

    S_pose = Σ_l β_l · h(v_l(i^A)) · h(v_l(j^B))
    S_move = Σ_l β_l · g[h(v_l(j^B) − v_l(i^A)) · h(v̇_l(i^A))] · g[h(v_l(j^B) − v_l(i^A)) · h(v̇_l(j^B))]
    g[x] = max(x, 0),   S = S_pose + S_move,   C = 1 / max(S, ε)

``h`` normalises to a unit vector and maps a zero vector to zero (never NaN).
The link directions ``v`` and their velocities ``v̇`` are the body-frame arrays
of :class:`engine.library.features.SegmentFeatures` (``last_dir``/``last_vel`` of A,
``first_dir``/``first_vel`` of B, each ``(N, L, 3)``).

Natural-successor rule: when B is A's natural successor (the next segment of
the same take, ``feats.next_row[a] == b``) the join was danced that way, so its
cost is the best any join can ever have, ``NATURAL_COST = 1 / S_max`` with
``S_max = 2`` (S_pose ≤ 1 and S_move ≤ 1). It is a constant, so it does not
depend on which other segments happen to be in a batch, and no other join can
beat it.

A segment is never its own successor: ``join_cost`` gives ``inf`` on A == B
(the path must not repeat a segment in adjacent bars), unless
``allow_self=True``.
"""
from __future__ import annotations

import numpy as np
from engine.messages import msg

EPS = 1e-3
S_MAX = 2.0
NATURAL_COST = 1.0 / S_MAX
DEFAULT_K = 64

# Elements of one (A, B, L) working array the batched S_move may allocate at once.
_CHUNK_ELEMS = 4_000_000


def _unit(v: np.ndarray) -> np.ndarray:
    """h(·): unit vectors along the last axis; zero vectors stay zero."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1.0), 0.0)


def _weights(weights, n_links: int) -> np.ndarray:
    if weights is None:
        from engine.library.features import LINK_WEIGHTS

        weights = LINK_WEIGHTS
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n_links,):
        raise ValueError(f"link weights must be ({n_links},), got {w.shape}")
    return w


def _rows(rows, n: int) -> np.ndarray:
    if rows is None:
        return np.arange(n)
    return np.atleast_1d(np.asarray(rows, dtype=np.int64))


def _s_move(a, ua, b, ub, beta) -> np.ndarray:
    """S_move for every pair of A rows × B rows; a, ua (A, L, 3), b, ub (B, L, 3) unit or zero.

    With d = b − a:  h(d)·u = (b·u − a·u) / |d|, and |d|² = |a|² + |b|² − 2 a·b,
    so only three per-link cross products between A and B are needed.
    """
    A, L, _ = a.shape
    B = b.shape[0]
    dtype = np.result_type(a.dtype, b.dtype)
    out = np.empty((A, B), dtype=dtype)
    a_ua = np.einsum("ali,ali->al", a, ua)  # (A, L)
    b_ub = np.einsum("bli,bli->bl", b, ub)  # (B, L)
    aa = np.einsum("ali,ali->al", a, a)
    bb = np.einsum("bli,bli->bl", b, b)
    step = max(1, _CHUNK_ELEMS // max(1, B * L))
    for s in range(0, A, step):
        sl = slice(s, min(A, s + step))
        ab = np.einsum("ali,bli->abl", a[sl], b)  # (a, B, L)
        b_ua = np.einsum("ali,bli->abl", ua[sl], b)
        a_ub = np.einsum("ali,bli->abl", a[sl], ub)
        n2 = aa[sl, None, :] + bb[None, :, :] - 2.0 * ab
        n = np.sqrt(np.maximum(n2, 0.0))
        inv = np.where(n > 1e-9, 1.0 / np.where(n > 1e-9, n, 1.0), 0.0)
        x1 = (b_ua - a_ua[sl, None, :]) * inv
        x2 = (b_ub[None, :, :] - a_ub) * inv
        out[sl] = np.einsum("abl,l->ab", np.maximum(x1, 0.0) * np.maximum(x2, 0.0), beta)
    return out


def _ends(feats, rows_a, rows_b, dtype=np.float64):
    # Index first, then convert: the feature arrays may hold 100,000 rows.
    a = _unit(np.asarray(np.asarray(feats.last_dir)[rows_a], dtype=dtype))
    ua = _unit(np.asarray(np.asarray(feats.last_vel)[rows_a], dtype=dtype))
    b = _unit(np.asarray(np.asarray(feats.first_dir)[rows_b], dtype=dtype))
    ub = _unit(np.asarray(np.asarray(feats.first_vel)[rows_b], dtype=dtype))
    return a, ua, b, ub


def join_similarity(feats, rows_a=None, rows_b=None, *, weights=None) -> np.ndarray:
    """S = S_pose + S_move for every join A→B: ``(len(rows_a), len(rows_b))``.

    ``feats`` has ``first_dir, last_dir, first_vel, last_vel (N, L, 3)``; rows
    default to all. S_pose is one matrix product with β folded in; S_move is
    batched in chunks of bounded memory. Values lie in [-1, 2].
    """
    n = np.shape(feats.last_dir)[0]
    rows_a = _rows(rows_a, n)
    rows_b = _rows(rows_b, n)
    a, ua, b, ub = _ends(feats, rows_a, rows_b)
    L = a.shape[1]
    beta = _weights(weights, L)
    s_pose = (a * beta[None, :, None]).reshape(len(rows_a), L * 3) @ b.reshape(len(rows_b), L * 3).T
    return s_pose + _s_move(a, ua, b, ub, beta)


def pair_similarity(feats, rows_a, rows_b, *, weights=None) -> np.ndarray:
    """S of the joins ``rows_a[p] → rows_b[p]`` only: ``(P,)`` (not all A × B pairs)."""
    rows_a = np.atleast_1d(np.asarray(rows_a, dtype=np.int64))
    rows_b = np.atleast_1d(np.asarray(rows_b, dtype=np.int64))
    a, ua, b, ub = _ends(feats, rows_a, rows_b)
    beta = _weights(weights, a.shape[1])
    s_pose = np.einsum("pli,pli->pl", a, b) @ beta
    d = _unit(b - a)
    g1 = np.maximum(np.einsum("pli,pli->pl", d, ua), 0.0)
    g2 = np.maximum(np.einsum("pli,pli->pl", d, ub), 0.0)
    return s_pose + (g1 * g2) @ beta


def pair_cost(feats, rows_a, rows_b, *, weights=None, natural=True) -> np.ndarray:
    """C of the joins ``rows_a[p] → rows_b[p]``: ``(P,)``, natural successors at ``NATURAL_COST``.

    No self-join ban here: this prices a given sequence (e.g. two locked bars).
    """
    rows_a = np.atleast_1d(np.asarray(rows_a, dtype=np.int64))
    rows_b = np.atleast_1d(np.asarray(rows_b, dtype=np.int64))
    c = cost_from_similarity(pair_similarity(feats, rows_a, rows_b, weights=weights))
    nxt = getattr(feats, "next_row", None)
    if natural and nxt is not None:
        c[(np.asarray(nxt)[rows_a] == rows_b) & (rows_b >= 0)] = NATURAL_COST
    return c


_END_CACHE: dict = {}


def unit_ends(feats):
    """float32 unit ``(last_dir, last_vel, first_dir, first_vel)`` of every row, components first
    ``(N, 3, L)`` (so per-link dot products are contiguous multiply-adds); cached per features object."""
    hit = _END_CACHE.get(id(feats))
    if hit is not None and hit[0] is feats:
        return hit[1]
    n = np.shape(feats.last_dir)[0]
    ends = tuple(np.ascontiguousarray(x.transpose(0, 2, 1))
                 for x in _ends(feats, np.arange(n), np.arange(n), dtype=np.float32))
    _END_CACHE.clear()
    _END_CACHE[id(feats)] = (feats, ends)
    return ends


def _s_broadcast(a, ua, b, ub, beta):
    """S for components-first ends ``(…, 3, L)`` that broadcast, e.g. all rows vs one row."""
    s_pose = _dot3(a, b) @ beta
    d = b - a
    n2 = _dot3(d, d)
    inv = 1.0 / np.sqrt(np.maximum(n2, 1e-12))
    inv[n2 < 1e-12] = 0.0
    g1 = np.maximum(_dot3(d, ua) * inv, 0.0)
    g2 = np.maximum(_dot3(d, ub) * inv, 0.0)
    return s_pose + (g1 * g2) @ beta


def costs_into(feats, row: int, *, weights=None) -> np.ndarray:
    """Exact ``C[a, row]`` for every segment ``a`` (N,), from float32 ends; self ``inf``, natural rule."""
    a, ua, b, ub = unit_ends(feats)
    beta = _weights(weights, a.shape[2]).astype(np.float32)
    c = cost_from_similarity(_s_broadcast(a, ua, b[row], ub[row], beta)).astype(np.float64)
    nxt = getattr(feats, "next_row", None)
    if nxt is not None:
        c[np.asarray(nxt) == row] = NATURAL_COST
    c[row] = np.inf
    return c


def costs_from(feats, row: int, *, weights=None) -> np.ndarray:
    """Exact ``C[row, b]`` for every segment ``b`` (N,), from float32 ends; self ``inf``, natural rule."""
    a, ua, b, ub = unit_ends(feats)
    beta = _weights(weights, a.shape[2]).astype(np.float32)
    c = cost_from_similarity(_s_broadcast(a[row], ua[row], b, ub, beta)).astype(np.float64)
    nxt = getattr(feats, "next_row", None)
    if nxt is not None and int(np.asarray(nxt)[row]) >= 0:
        c[int(np.asarray(nxt)[row])] = NATURAL_COST
    c[row] = np.inf
    return c


def cost_from_similarity(s: np.ndarray) -> np.ndarray:
    """C = 1 / max(S, ε)."""
    return 1.0 / np.maximum(s, EPS)


def _natural_mask(feats, rows_a, rows_b) -> np.ndarray:
    nxt = getattr(feats, "next_row", None)
    if nxt is None:
        return np.zeros((len(rows_a), len(rows_b)), dtype=bool)
    nxt = np.asarray(nxt)[rows_a]
    return (nxt[:, None] == rows_b[None, :]) & (nxt[:, None] >= 0)


def join_cost(feats, rows_a=None, rows_b=None, *, weights=None, natural=True, allow_self=False) -> np.ndarray:
    """Join costs ``C (A, B)``: 1/max(S, ε), natural successors at ``NATURAL_COST``, self-joins ``inf``."""
    n = np.shape(feats.last_dir)[0]
    rows_a = _rows(rows_a, n)
    rows_b = _rows(rows_b, n)
    c = cost_from_similarity(join_similarity(feats, rows_a, rows_b, weights=weights))
    if natural:
        c[_natural_mask(feats, rows_a, rows_b)] = NATURAL_COST
    if not allow_self:
        c[rows_a[:, None] == rows_b[None, :]] = np.inf
    return c


# ---------------------------------------------------------------------------
# Successor table: the best K successors of every segment, for large libraries
# ---------------------------------------------------------------------------
def build_successor_table(feats, k: int = DEFAULT_K, *, weights=None, candidates: int | None = None,
                          chunk: int = 256, block: int = 16, progress=None):
    """The ``k`` cheapest successors of every segment: ``(rows (N, k) int32, costs (N, k) float32)``.

    Sorted by cost along each row; rows pad with -1 / inf when N - 1 < k.
    Exact C is computed on a candidate set per segment: the ``candidates``
    (default 4k) successors with the highest S_pose, plus the natural
    successor. S_pose for a chunk of segments against all is one float32
    matrix product; the top candidates are found exactly without sorting whole
    rows: the columns are dealt into blocks of ``block``, and the top
    ``candidates`` entries all lie in the ``candidates`` blocks with the largest
    maxima. Since S_move ∈ [0, 1], a pair is missed only when its S_move
    outweighs a lower S_pose; ``bench/bench_generate.py`` measures the recall
    and what it costs against the exact path.
    """
    n = np.shape(feats.last_dir)[0]
    k_eff = min(k, max(n - 1, 0))
    m = min(n - 1, candidates if candidates is not None else 4 * k)
    out_rows = np.full((n, k), -1, dtype=np.int32)
    out_cost = np.full((n, k), np.inf, dtype=np.float32)
    if k_eff == 0:
        return out_rows, out_cost
    all_rows = np.arange(n)
    a_all, ua_all, b_all, ub_all = _ends(feats, all_rows, all_rows, dtype=np.float32)
    L = a_all.shape[1]
    beta = _weights(weights, L).astype(np.float32)
    n_pad = -(-n // block) * block
    a_flat = (a_all * beta[None, :, None]).reshape(n, L * 3)
    b_flat_t = np.zeros((L * 3, n_pad), dtype=np.float32)
    b_flat_t[:, :n] = b_all.reshape(n, L * 3).T
    # Per-link scalars of each side, so a pair needs only three per-link dot products.
    a_ua = np.einsum("nli,nli->nl", a_all, ua_all)
    b_ub = np.einsum("nli,nli->nl", b_all, ub_all)
    a_sq = np.einsum("nli,nli->nl", a_all, a_all)
    b_sq = np.einsum("nli,nli->nl", b_all, b_all)
    # Components-first copies (N, 3, L): a per-link dot product is then three
    # multiply-adds of contiguous (…, L) arrays.
    b3 = np.ascontiguousarray(b_all.transpose(0, 2, 1))
    ub3 = np.ascontiguousarray(ub_all.transpose(0, 2, 1))
    a3 = np.ascontiguousarray(a_all.transpose(0, 2, 1))
    ua3 = np.ascontiguousarray(ua_all.transpose(0, 2, 1))
    nxt = np.asarray(getattr(feats, "next_row", np.full(n, -1)), dtype=np.int64)
    n_blocks = n_pad // block
    use_blocks = n_blocks >= 8 * m
    pose = np.empty((chunk, n_pad), dtype=np.float32)
    for s in range(0, n, chunk):
        rows = all_rows[s:s + chunk]
        c = len(rows)
        pz = pose[:c]
        np.matmul(a_flat[rows], b_flat_t, out=pz)  # (c, N) S_pose
        pz[:, n:] = -np.inf
        pz[np.arange(c), rows] = -np.inf
        if use_blocks:
            # Block j holds columns j, j + n_blocks, j + 2·n_blocks, …: its maximum is then
            # an elementwise maximum of contiguous rows (fast), and any partition will do.
            top_b = _top_columns(pz.reshape(c, block, n_blocks).max(axis=1), m)  # (c, m) blocks
            cols = (top_b[:, :, None] + n_blocks * np.arange(block)[None, None, :]).reshape(c, -1)
            keep = _top_columns(np.take_along_axis(pz, cols, axis=1), m)
            cand = np.take_along_axis(cols, keep, axis=1)  # (c, m)
        else:
            cand = _top_columns(pz[:, :n], m)
        nat = nxt[rows]
        # The natural successor joins as one more column (a dummy where there is
        # none, or where it is a candidate already).
        extra = (nat < 0) | (cand == nat[:, None]).any(axis=1)
        cand = np.concatenate([cand, np.where(nat >= 0, nat, cand[:, 0])[:, None]], axis=1)  # (c, m+1)
        pair_pose = np.take_along_axis(pz, cand, axis=1)
        gb, gub = b3[cand], ub3[cand]  # (c, m+1, 3, L)
        ga, gua = a3[rows][:, None], ua3[rows][:, None]  # (c, 1, 3, L)
        ab = _dot3(gb, ga)  # per-link dot products, (c, m+1, L)
        b_ua = _dot3(gb, gua)
        a_ub = _dot3(gub, ga)
        del gb, gub
        nrm2 = a_sq[rows][:, None] + b_sq[cand] - 2 * ab
        inv = 1.0 / np.sqrt(np.maximum(nrm2, 1e-12))
        inv[nrm2 < 1e-12] = 0.0
        x1 = b_ua
        x1 -= a_ua[rows][:, None]
        x1 *= inv
        x2 = b_ub[cand]
        x2 -= a_ub
        x2 *= inv
        np.maximum(x1, 0, out=x1)
        np.maximum(x2, 0, out=x2)
        x1 *= x2
        s_move = x1 @ beta
        cost = 1.0 / np.maximum(pair_pose + s_move, EPS)
        cost[cand == nat[:, None]] = NATURAL_COST
        cost[~np.isfinite(pair_pose)] = np.inf  # padding / self
        cost[extra, -1] = np.inf
        best = np.argsort(cost, axis=1, kind="stable")[:, :k]
        out_rows[rows, :best.shape[1]] = np.take_along_axis(cand, best, axis=1)
        out_cost[rows, :best.shape[1]] = np.take_along_axis(cost, best, axis=1)
        if progress is not None:
            progress.update(min(1.0, (s + c) / n), msg("progress.successors", "successor table"))
    out_rows[~np.isfinite(out_cost)] = -1
    return out_rows, out_cost


def _dot3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per-link dot products of components-first arrays ``(…, 3, L)`` → ``(…, L)``."""
    out = u[..., 0, :] * v[..., 0, :]
    out += u[..., 1, :] * v[..., 1, :]
    out += u[..., 2, :] * v[..., 2, :]
    return out


def _top_columns(x: np.ndarray, m: int) -> np.ndarray:
    """Column indices ``(R, m)`` of the ``m`` largest entries of each row of ``x`` (any order).

    A partition for the threshold and one comparison; ``argpartition`` (much
    slower) only when ties at the threshold make a row's count differ from m.
    """
    R, W = x.shape
    if m >= W:
        return np.tile(np.arange(W), (R, 1))
    thr = np.partition(x, W - m, axis=1)[:, W - m]
    mask = x >= thr[:, None]
    if np.all(mask.sum(axis=1) == m):
        return np.nonzero(mask)[1].reshape(R, m)
    return np.argpartition(x, W - m, axis=1)[:, W - m:]


class SuccessorGraph:
    """The successor table as edges sorted by target, for the path's min-plus steps.

    ``src (E,)``, ``w (E,)`` float32 edge costs, ``targets (T,)`` the rows that
    have incoming edges, ``starts (T,)`` where each target's edges begin.
    ``k`` keeps only each segment's ``k`` best successors (the table's columns
    are sorted by cost).
    """

    def __init__(self, rows: np.ndarray, costs: np.ndarray, k: int | None = None):
        if k is not None:
            rows, costs = rows[:, :k], costs[:, :k]
        n, k = rows.shape
        src = np.repeat(np.arange(n, dtype=np.int32), k)
        dst = rows.reshape(-1)
        w = costs.reshape(-1)
        ok = (dst >= 0) & np.isfinite(w)
        src, dst, w = src[ok], dst[ok], w[ok]
        order = np.argsort(dst, kind="stable")
        self.src = src[order]
        self.w = w[order].astype(np.float32)
        dst = dst[order]
        self.targets, self.starts = np.unique(dst, return_index=True)
        self.ends = np.append(self.starts[1:], len(dst))
        self.n = n
        self.k = k
        self._buf = np.empty(len(self.src), dtype=np.float32)

    def relax(self, cost: np.ndarray) -> np.ndarray:
        """``new[b] = min_a cost[a] + C[a, b]`` over the table's edges (float32); inf where b has none."""
        buf = self._buf
        np.take(cost.astype(np.float32, copy=False), self.src, out=buf)
        buf += self.w
        new = np.full(self.n, np.inf, dtype=np.float32)
        new[self.targets] = np.minimum.reduceat(buf, self.starts)
        return new

    def best_source(self, cost: np.ndarray, b: int) -> int:
        """The predecessor of ``b`` that :meth:`relax` chose (ties: the first)."""
        i = int(np.searchsorted(self.targets, b))
        s, e = self.starts[i], self.ends[i]
        vals = cost[self.src[s:e]].astype(np.float32) + self.w[s:e]
        return int(self.src[s + int(np.argmin(vals))])


_GRAPHS: dict = {}


def successor_table(library, k: int = DEFAULT_K, *, progress=None):
    """The successor table of ``library`` (see :func:`build_successor_table`), cached with it.

    Built once per ``library.revision`` and stored with ``library.store_array``.
    """
    key = f"{library.revision}:k{k}:v2"
    rows = library.load_array("successor_rows", key)
    costs = library.load_array("successor_costs", key)
    if rows is not None and costs is not None and rows.shape == (len(library), k):
        return rows, costs
    rows, costs = build_successor_table(library.features, k, progress=progress)
    library.store_array("successor_rows", key, rows)
    library.store_array("successor_costs", key, costs)
    return rows, costs


def successor_graph(library, k: int = DEFAULT_K, *, dp_k: int | None = None, progress=None) -> SuccessorGraph:
    """:class:`SuccessorGraph` of the library's table (its ``dp_k`` best columns, default
    all ``k``), kept in memory per (file, revision, k, dp_k)."""
    key = (str(getattr(library, "path", id(library))), library.revision, k, dp_k)
    g = _GRAPHS.get(key)
    if g is None:
        g = SuccessorGraph(*successor_table(library, k, progress=progress), k=dp_k)
        _GRAPHS.clear()  # one library at a time is plenty
        _GRAPHS[key] = g
    return g
