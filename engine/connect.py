"""Connectivity between segments (SPEC §5.2, paper eqs. 5–8) and the successor table.

For a join from segment A (its last frame ``i``) to segment B (its first frame
``j``), per link ``l`` with weights ``β_l`` summing to 1::

    S_pose = Σ_l β_l · h(v_l(i^A)) · h(v_l(j^B))
    S_move = Σ_l β_l · g[h(v_l(j^B) − v_l(i^A)) · h(v̇_l(i^A))] · g[h(v_l(j^B) − v_l(i^A)) · h(v̇_l(j^B))]
    g[x] = max(x, 0),   S = S_pose + S_move,   C = 1 / max(S, ε)

``h`` normalises to a unit vector and maps a zero vector to zero (never NaN).
The link directions ``v`` and their velocities ``v̇`` are the body-frame arrays
of :class:`engine.features.SegmentFeatures` (``last_dir``/``last_vel`` of A,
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
        from .features import LINK_WEIGHTS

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
    a = _unit(np.asarray(feats.last_dir, dtype=dtype)[rows_a])
    ua = _unit(np.asarray(feats.last_vel, dtype=dtype)[rows_a])
    b = _unit(np.asarray(feats.first_dir, dtype=dtype)[rows_b])
    ub = _unit(np.asarray(feats.first_vel, dtype=dtype)[rows_b])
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
                          chunk: int = 256, seed: int = 0, progress=None):
    """The ``k`` cheapest successors of every segment: ``(rows (N, k) int32, costs (N, k) float32)``.

    Sorted by cost along each row; rows pad with -1 / inf when N - 1 < k. Exact C
    is computed on a candidate set per segment: the ``candidates`` (default 4k)
    successors with the highest S_pose (one float32 matrix product per chunk,
    cut at a threshold estimated from a column sample), plus the natural
    successor. Since S_move ∈ [0, 1], a pair is missed only when its S_move
    outweighs a lower S_pose; ``bench/bench_generate.py`` measures what that
    costs against the exact path.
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
    a_flat = (a_all * beta[None, :, None]).reshape(n, L * 3)
    b_flat_t = np.ascontiguousarray(b_all.reshape(n, L * 3).T)
    nxt = np.asarray(getattr(feats, "next_row", np.full(n, -1)), dtype=np.int64)
    rng = np.random.default_rng(seed)
    sample = None
    if n > 20 * m:
        sample = np.sort(rng.choice(n, size=max(20 * m, n // 10), replace=False))
    for s in range(0, n, chunk):
        rows = all_rows[s:s + chunk]
        pose = a_flat[rows] @ b_flat_t  # (c, N) S_pose
        pose[np.arange(len(rows)), rows] = -np.inf
        if m >= n - 1:
            r_idx, c_idx = np.nonzero(np.isfinite(pose))
        else:
            if sample is not None:
                # Threshold giving about m candidates, from a sample of columns.
                sub = pose[:, sample]
                kth = max(1, int(round(m * len(sample) / n)))
                thr = np.partition(sub, sub.shape[1] - kth, axis=1)[:, sub.shape[1] - kth]
            else:
                thr = np.partition(pose, n - m, axis=1)[:, n - m]
            mask = pose >= thr[:, None]
            short = np.nonzero(mask.sum(axis=1) < k_eff)[0]
            for i in short:  # rare: the sample threshold was too high for this row
                t = np.partition(pose[i], n - m)[n - m]
                mask[i] = pose[i] >= t
            r_idx, c_idx = np.nonzero(mask)
        # The natural successor is always a candidate.
        nat = nxt[rows]
        has = nat >= 0
        r_idx = np.concatenate([r_idx, np.nonzero(has)[0]])
        c_idx = np.concatenate([c_idx, nat[has]])
        pair_pose = pose[r_idx, c_idx]
        ga, gua = a_all[rows[r_idx]], ua_all[rows[r_idx]]
        gb, gub = b_all[c_idx], ub_all[c_idx]
        d = gb - ga
        nrm = np.linalg.norm(d, axis=-1)
        inv = np.where(nrm > 1e-6, 1.0 / np.where(nrm > 1e-6, nrm, 1.0), 0.0)
        x1 = np.einsum("pli,pli->pl", d, gua) * inv
        x2 = np.einsum("pli,pli->pl", d, gub) * inv
        s_move = (np.maximum(x1, 0) * np.maximum(x2, 0)) @ beta
        cost = 1.0 / np.maximum(pair_pose + s_move, EPS)
        cost[c_idx == nat[r_idx]] = NATURAL_COST
        # Per row: the k cheapest (duplicates of the natural successor sort together).
        order = np.lexsort((c_idx, cost, r_idx))
        r_o, c_o, cost_o = r_idx[order], c_idx[order], cost[order]
        keep = np.ones(len(order), dtype=bool)
        keep[1:] = (r_o[1:] != r_o[:-1]) | (c_o[1:] != c_o[:-1])
        r_o, c_o, cost_o = r_o[keep], c_o[keep], cost_o[keep]
        first = np.searchsorted(r_o, np.arange(len(rows)))
        rank = np.arange(len(r_o)) - first[r_o]
        sel = rank < k
        out_rows[rows[r_o[sel]], rank[sel]] = c_o[sel]
        out_cost[rows[r_o[sel]], rank[sel]] = cost_o[sel]
        if progress is not None:
            progress.update(min(1.0, (s + len(rows)) / n), "successor table")
    return out_rows, out_cost


def successor_table(library, k: int = DEFAULT_K, *, progress=None):
    """The successor table of ``library`` (see :func:`build_successor_table`), cached with it.

    Built once per ``library.revision`` and stored with ``library.store_array``.
    """
    key = f"{library.revision}:k{k}:v1"
    rows = library.load_array("successor_rows", key)
    costs = library.load_array("successor_costs", key)
    if rows is not None and costs is not None and rows.shape == (len(library), k):
        return rows, costs
    rows, costs = build_successor_table(library.features, k, progress=progress)
    library.store_array("successor_rows", key, rows)
    library.store_array("successor_costs", key, costs)
    return rows, costs
