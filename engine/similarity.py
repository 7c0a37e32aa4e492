"""Motion similarity ``Sim`` and dissimilarity ``D = 1 - Sim`` between segments (SPEC §3).

The paper uses the eigen-based measure of Wang et al. 2014 (its reference [8]),
whose full text we do not have. **Our reading of it** is the Eros measure of
Yang and Shahabi: for each segment, the covariance matrix of its per-frame pose
vectors (body-frame link directions, concatenated: ``D = 3 × links``) is
decomposed; two segments compare by the eigenvalue-weighted agreement of
corresponding eigenvectors,

    Sim(a, b) = Σ_k w_k |u_k^a · u_k^b|,    w_k = (λ̂_k^a + λ̂_k^b) / 2,

``λ̂`` the eigenvalues normalised to sum 1 over the kept ``K`` vectors. With
unit eigenvectors and weights summing to 1 this lies in [0, 1] and is
symmetric; ``|·|`` makes it independent of the eigenvectors' signs. We clip to
[0, 1] and set ``Sim(a, a) = 1`` exactly, so float rounding never shows.

Every function here takes ``feats``: anything with ``eig_vecs (N, K, D)`` and
``eig_vals (N, K)`` (``engine.features.SegmentFeatures`` is one). Rows against
the library are computed with BLAS over the whole library at once, never a
Python loop per segment; memory is O(N·K·D), never an N×N matrix.
"""
from __future__ import annotations

import numpy as np

DEFAULT_K = 6

# An eigenvalue below this fraction of the largest is numerical noise (the
# covariance of F frames has rank at most F - 1): its vector is arbitrary, so
# it is stored as zeros with weight 0, which keeps signatures deterministic.
_RANK_TOL = 1e-9


def eigen_signature(X, k: int = DEFAULT_K) -> tuple[np.ndarray, np.ndarray]:
    """Top-``k`` principal directions of a segment's poses.

    ``X (F, D)``: one pose vector per frame. Returns ``vecs (k, D) float32``
    (unit rows, sorted by decreasing eigenvalue) and ``vals (k,) float32``
    normalised to sum 1. Directions beyond the covariance's rank (``F - 1``)
    or beyond ``D`` are zero rows with value 0. Signs are deterministic: each
    vector's largest-magnitude component is positive. A segment that does not
    move at all (zero covariance) gets all-zero values; it then matches
    nothing but itself.
    """
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise ValueError(f"pose matrix must be (F, D), got shape {X.shape}")
    F, D = X.shape
    vecs = np.zeros((k, D), dtype=np.float32)
    vals = np.zeros(k, dtype=np.float32)
    if F < 2 or D == 0:
        return vecs, vals
    Xc = X - X.mean(axis=0)
    cov = Xc.T @ Xc / (F - 1)
    lam, U = np.linalg.eigh(cov)  # ascending
    order = np.argsort(-lam, kind="stable")[:k]
    lam, U = np.clip(lam[order], 0.0, None), U[:, order].T  # (m, D), m = min(k, D)
    if lam.size == 0 or lam[0] <= 0.0:
        return vecs, vals
    keep = lam > _RANK_TOL * lam[0]
    lam, U = lam[keep], U[keep]
    pivot = np.argmax(np.abs(U), axis=1)
    U = U * np.sign(U[np.arange(len(U)), pivot])[:, None]
    m = len(lam)
    vecs[:m] = U
    vals[:m] = lam / lam.sum()
    return vecs, vals


def similarity(feats, row: int) -> np.ndarray:
    """``Sim`` of segment ``row`` against every segment: ``(N,) float32`` in [0, 1]."""
    V = feats.eig_vecs
    W = feats.eig_vals
    row = int(row)
    dots = np.abs(np.einsum("nkd,kd->nk", V, V[row]))
    sim = np.einsum("nk,nk->n", W + W[row], dots) * 0.5
    np.clip(sim, 0.0, 1.0, out=sim)
    sim[row] = 1.0
    return sim


# Rows of the library processed together by ``_eros``: small enough that a
# block and its partial products stay in cache (and that BLAS does not spread
# a tiny product over threads), large enough that Python overhead is noise.
_BLOCK = 1024


def _eros(V, W, P, Wp) -> np.ndarray:
    """``Sim`` of every row of ``V (n, K, D)`` (weights ``W (n, K)``) against every
    row of ``P (R, K, D)`` (``Wp (R, K)``): ``(n, R) float32``, not yet clipped.

    Block by block over ``V``: one batched BLAS product over the ``K`` eigen
    indices per block, so ``V``'s memory is read once for all ``R`` rows.
    """
    n, K, _ = V.shape
    R = len(P)
    out = np.empty((n, R), dtype=np.float32)
    PT = np.ascontiguousarray(P.transpose(1, 2, 0))  # (K, D, R)
    WpT = np.ascontiguousarray(Wp.T)[:, None, :]  # (K, 1, R)
    for a in range(0, n, _BLOCK):
        b = min(n, a + _BLOCK)
        dots = np.matmul(V[a:b].transpose(1, 0, 2), PT)  # (K, b-a, R)
        np.abs(dots, out=dots)
        dots *= W[a:b].T[:, :, None] + WpT
        dots.sum(axis=0, out=out[a:b])
    out *= 0.5
    return out


def similarity_rows(feats, rows) -> np.ndarray:
    """``Sim`` of every library segment against each of ``rows``: ``(N, R) float32``.

    A single pass over the feature memory for all ``R`` rows together; this is
    what the search uses to fold a page of picks and new good marks into its
    running minimum and maximum.
    """
    V, W = feats.eig_vecs, feats.eig_vals
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    if len(rows) == 0:
        return np.zeros((V.shape[0], 0), dtype=np.float32)
    out = _eros(V, W, V[rows], W[rows])
    np.clip(out, 0.0, 1.0, out=out)
    out[rows, np.arange(len(rows))] = 1.0
    return out


def similarity_matrix(feats, rows_a, rows_b) -> np.ndarray:
    """``Sim`` between two sets of segments: ``(A, B) float32`` in [0, 1]."""
    rows_a = np.asarray(rows_a, dtype=np.int64).reshape(-1)
    rows_b = np.asarray(rows_b, dtype=np.int64).reshape(-1)
    V, W = feats.eig_vecs, feats.eig_vals
    sim = _eros(V[rows_a], W[rows_a], V[rows_b], W[rows_b])
    np.clip(sim, 0.0, 1.0, out=sim)
    sim[rows_a[:, None] == rows_b[None, :]] = 1.0
    return sim


def dissimilarity_matrix(feats, rows_a, rows_b) -> np.ndarray:
    """``D = 1 - Sim`` between two sets of segments, ``(A, B)``."""
    return 1.0 - similarity_matrix(feats, rows_a, rows_b)


def mean_pairwise_dissimilarity(feats, rows) -> float:
    """The paper's eq. 9: mean of ``D`` over the pairs of a page, ``(2/(n(n-1))) Σ_{i<j} D``.

    For a page of 6 this is ``(1/15) Σ_{i<j} D(m_i, m_j)``. NaN for fewer than 2 rows.
    """
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    n = len(rows)
    if n < 2:
        return float("nan")
    Dm = dissimilarity_matrix(feats, rows, rows)
    iu = np.triu_indices(n, 1)
    return float(Dm[iu].mean())
