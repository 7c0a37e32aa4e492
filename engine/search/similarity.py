"""Motion similarity ``Sim`` and dissimilarity ``D = 1 - Sim`` between segments (SPEC §3, §4).

Two measures, chosen per search (Settings ▸ Similarity; ``MEASURES``):

**"moves" — the product's default: the shape of the move over its bar.**
Each segment's body-frame link directions (the pose of SPEC §3, ``L = 16``
links, each weighted by ``sqrt(β_l)``) are sampled at ``TRAJ_SAMPLES = 16``
points *through its own four beats* (so tempo and small timing drift inside
the bar do not matter), then low-passed to the first ``TRAJ_HARMONICS = 4``
harmonics of the bar (one per beat: the move's shape, not capture jitter).
The mean pose (harmonic 0) is kept at weight ``TRAJ_DC_WEIGHT`` so that two
segments holding the same posture but moving differently are told apart. The
vector is scaled to unit length: ``traj (TRAJ_DIM = 432,)`` per segment, 1.7 kB
in float32. Two moves compare by the best cosine over circular time shifts of
up to ±½ beat in steps of ⅛ beat (a phase rotation of each harmonic, so the
shifts cost one matrix product with 9 columns per query, one pass over the
library's ``traj`` array),

    c(a, b) = max_{|s| ≤ ½ beat} ⟨traj_a, shift_s traj_b⟩,   Sim = exp(−(1 − c) / MOVES_SIGMA),

symmetric (the shift set is), 1 for a move against itself, in (0, 1]. Because
link directions are unit vectors on the canonical skeleton, it does not
depend on the source skeleton or body size.

*Why this and not the paper's Eros* (measured on all 18 takes of
``../shared/data/motions``, 360 segments, by ``experiment taste`` and the
prototype behind it): Eros compares the k-th eigenvector of one segment with
the k-th of the other, so two performances of one move whose variance is split
differently over the eigenvectors score like strangers. The same take on two
skeletons scored 0.92–0.97 under both, but Eros put the library's mean pair at
0.216 with a 90th percentile of 0.36, leaving "more like this" nothing to
hold on to, and simulated creators found their move no more often with marks
than with random pages (34% vs 33% after five searches). Under "moves" the
same-take twins score ≥ 0.9 and a page after one mark is measurably nearer the
wanted move (the figures are in ``docs/search.md``). A figure danced again
eight counts later in a salsa take scores about the same as the library's
median pair under *both* measures and under a plain pose-trajectory distance:
the CMU salsa figures are not repeated closely enough, at the segment phase
the tempo estimate gives, for any pose measure to single them out.

**"eros" — the paper's measure** (Settings ▸ Similarity ▸ Paper), kept exactly:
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
``eig_vals (N, K)`` (Eros) and ``traj (N, TRAJ_DIM)`` ("moves");
``engine.library.features.SegmentFeatures`` is one. ``measure`` names which. Rows against
the library are computed with BLAS over the whole library at once, never a
Python loop per segment; memory is O(N·K·D), never an N×N matrix. "moves"
against a library of ``KERNEL_ROWS`` or more goes through the compiled kernel
of :mod:`engine.search.kernel` (about twice numpy's speed there; ``docs/search.md``
"Speed").
"""
from __future__ import annotations

import threading
import weakref

import numpy as np

from engine.library.features import BODY_PARTS, PART_LINKS, PART_POSITIONS, WHOLE_BODY
from engine.library.signatures import TRAJ_DIM, TRAJ_HARMONICS, TRAJ_POSE_DIM, TRAJ_SAMPLES
from engine.search import kernel as moves_kernel

MOVES_SIGMA = 0.3  # c = 1 - 0.03 (same take, another skeleton) gives Sim 0.9
# On a part's joint positions the mean pose weighs more (the head is always above the hips) and cosines
# crowd near 1: a narrower σ gives them the whole body's spread (docs/decisions/020-part-marks-compare-positions.md).
PART_SIGMA = MOVES_SIGMA / 2

# Circular shifts tried, in samples (⅛ beat steps up to ±½ beat).
_SHIFTS = np.arange(-2.0, 2.0001, 0.5)
_HARM = np.arange(1, TRAJ_HARMONICS + 1)
_SHIFT_COS = np.cos(2 * np.pi * np.outer(_SHIFTS, _HARM) / TRAJ_SAMPLES).astype(np.float32)  # (S, H)
_SHIFT_SIN = np.sin(2 * np.pi * np.outer(_SHIFTS, _HARM) / TRAJ_SAMPLES).astype(np.float32)
_SHIFT_TRIG = np.ascontiguousarray(np.concatenate([_SHIFT_COS.T, _SHIFT_SIN.T]))  # (2H, S)
_SHIFT_TRIG_T = np.ascontiguousarray(_SHIFT_TRIG.T)  # (S, 2H)
# The same shifts folded for the compiled kernel: cos θ_hs (rows 0–3) and sin θ_hs (rows 4–7) for the
# non-negative shifts 0, ⅛, … ½ beat (the negative ones are their mirror images).
KERNEL_TRIG = np.ascontiguousarray(np.concatenate([_SHIFT_COS.T, _SHIFT_SIN.T])[:, _SHIFTS >= 0], dtype=np.float32)


# Libraries at least this large compute "moves" with the compiled kernel
# (engine.search.kernel) when numba is there; smaller ones, or without numba,
# with numpy. The numbers agree to float32 rounding; the choice depends only on
# the library's size, so a session and its replay always take the same path.
KERNEL_ROWS = 4096


def warm(n_rows: int, measure: str) -> None:
    """Get ready for searches over ``n_rows`` segments: when they will use the
    compiled kernel, start importing and compiling it on a background thread
    (``SearchSession`` calls this; its first page does not need the kernel)."""
    if measure == "moves" and n_rows >= KERNEL_ROWS:
        moves_kernel.warm()


def _moves(feats, rows_a, rows_b, compiled: bool = True, part: str = WHOLE_BODY) -> np.ndarray:
    """"moves" Sim of library rows ``rows_a`` (None: every row) against ``rows_b``:
    ``(A, B) float32`` in (0, 1]. ``compiled=False``: numpy whatever the size.
    ``part``: on that body part's links only (:func:`_moves_part`)."""
    if part != WHOLE_BODY:
        return _moves_part(feats, rows_a, rows_b, compiled, part)
    traj = feats.traj
    T = traj if rows_a is None else traj[rows_a]
    if _use_kernel(traj, rows_b, compiled):
        symmetric = rows_a is not None and np.array_equal(rows_a, rows_b)
        # Column by column, as the kernel wrote it.
        return np.exp(moves_kernel.log_sims(T, None if symmetric else traj[rows_b], MOVES_SIGMA, KERNEL_TRIG, symmetric))
    return _moves_numpy(T, traj[rows_b])


def _use_kernel(traj, rows_b, compiled: bool) -> bool:
    return compiled and len(traj) >= KERNEL_ROWS and len(rows_b) > 0 and moves_kernel.available()


def _moves_part(feats, rows_a, rows_b, compiled: bool, part: str) -> np.ndarray:
    """"moves" Sim on one body part: the same measure on where the part's
    joints are relative to the hips (``PART_POSITIONS[part]``, ``M``, applied
    to every pose block of the signature) instead of its links' directions,

        c_P(a, b) = max_s ⟨M t_a, shift_s M t_b⟩ / (|M t_a| |M t_b|),   Sim = exp(−(1 − c_P) / PART_SIGMA).

    A shift turns each harmonic of every link alike, so it commutes with ``M``:
    ``⟨M t, shift M q⟩ = ⟨t, shift G q⟩`` with ``G = MᵀM``. The query is turned
    by ``G`` and scaled here, the library row divided by its part's length after
    the shift maximum (:func:`part_lengths`, computed once per library), and the
    pass over the library is the same one-pass product as the whole body's,
    compiled or not (``M``'s largest singular value is 1, so the cosine before
    that division is at most 1 and the kernel's clip at 1 never bites).
    ``(A, B) float32``."""
    traj = feats.traj
    lengths = part_lengths(feats, part)
    T = traj if rows_a is None else traj[rows_a]
    Q = (traj[rows_b].reshape(len(rows_b), -1, TRAJ_POSE_DIM) @ _PART_GRAM[part]).reshape(len(rows_b), -1)
    q_len = lengths[rows_b]
    np.divide(Q, q_len[:, None], out=Q, where=q_len[:, None] > 0)
    if _use_kernel(traj, rows_b, compiled):
        c = moves_kernel.log_sims(T, Q, 1.0, KERNEL_TRIG)  # σ = 1: c - 1
    else:
        c = _moves_numpy(T, Q, sigma=1.0, log=True)
    c += 1.0
    t_len = (lengths if rows_a is None else lengths[rows_a])[:, None]
    np.divide(c, t_len, out=c, where=t_len > 0)
    if np.any(t_len <= 0):  # a part whose signature is all zeros: like nothing
        c[np.flatnonzero(t_len[:, 0] <= 0)] = 0.0
    np.minimum(c, 1.0, out=c)
    c -= 1.0
    c *= 1.0 / PART_SIGMA
    return np.exp(c, out=c)


# Per body part, ``G = MᵀM`` of its joint-position map, for one pose block of a signature.
_PART_GRAM = {p: (m.T @ m).astype(np.float32) for p, m in PART_POSITIONS.items()}
_lengths_lock = threading.Lock()
_lengths: dict = {}  # id(feature array) -> (weakref to it, {part: lengths})


def part_lengths(feats, part: str) -> np.ndarray:
    """The length of each library row's signature mapped to ``part``'s joint
    positions, ``|M t|``: ``(N,) float32`` ("moves": of ``traj``; "eros" does
    not use it). Computed once per feature array (a pass over it) and kept
    while the array lives."""
    traj = feats.traj
    if _check_part(part) == WHOLE_BODY:
        return np.linalg.norm(traj, axis=1).astype(np.float32)
    with _lengths_lock:
        ref, per_part = _lengths.get(id(traj), (None, None))
        if ref is None or ref() is not traj:
            per_part = {}
            _lengths[id(traj)] = (weakref.ref(traj, lambda _r, k=id(traj): _lengths.pop(k, None)), per_part)
        got = per_part.get(part)
    if got is None:
        # Every part at once, a block of rows at a time: one pass over the array.
        names = list(PART_POSITIONS)
        maps = np.concatenate([PART_POSITIONS[p] for p in names]).T.astype(np.float32)  # (POSE_DIM, Σ 3·J_P)
        owner = np.repeat(np.arange(len(names)), [len(PART_POSITIONS[p]) for p in names])
        which = (owner[:, None] == np.arange(len(names))[None, :]).astype(np.float32)  # (Σ 3·J_P, parts)
        sq = np.empty((len(traj), len(names)), dtype=np.float32)
        for a in range(0, len(traj), 8192):
            block = traj[a:a + 8192]
            pos = block.reshape(-1, TRAJ_POSE_DIM) @ maps  # every pose block a row: one 2-D product, not a batch
            pos *= pos
            sq[a:a + 8192] = pos.reshape(len(block), -1, maps.shape[1]).sum(axis=1) @ which
        lengths = np.sqrt(np.maximum(sq, 0.0))
        with _lengths_lock:
            for j, p in enumerate(names):
                per_part[p] = np.ascontiguousarray(lengths[:, j])
            got = per_part[part]
    return got


def _moves_numpy(T, Q, sigma: float = MOVES_SIGMA, log: bool = False) -> np.ndarray:
    """:func:`_moves` with numpy and BLAS.

    A shift by ``s`` turns harmonic ``h`` of the query by the angle
    ``θ = 2π h s / T``, so ``⟨t, shift_s q⟩ = dc + Σ_h (A_h cos θ + B_h sin θ)``
    with ``A_h = ⟨t_h, q_h⟩`` and ``B_h`` the cross term of the real and
    imaginary parts: ``1 + 2H`` block products per pair, whatever the number
    of shifts (816 multiplications instead of 9 × 432), then the shifts are
    a small product over ``H``.
    """
    T = np.asarray(T, dtype=np.float32)
    Q = np.asarray(Q, dtype=np.float32)
    n, R, P, H = len(T), len(Q), TRAJ_POSE_DIM, TRAJ_HARMONICS
    out = np.empty((R, n), dtype=np.float32)  # returned transposed: column by column, as the kernel's
    # Per harmonic, the query block and its quarter turn (re, im) -> (-im, re), side by side.
    W = []
    for h in range(H):
        q = Q[:, P + 2 * P * h:P + 2 * P * (h + 1)]
        quarter = np.concatenate([-q[:, P:], q[:, :P]], axis=1)
        W.append(np.ascontiguousarray(np.concatenate([q, quarter], axis=0).T))  # (2P, 2R)
    QdcT = np.ascontiguousarray(Q[:, :P].T)
    # Few, large blocks: each block costs five skinny BLAS calls, whose overhead,
    # not their arithmetic, dominates at small R.
    step = max(1, min(n, (1 << 22) // max(R, 1) // (2 * H + TRAJ_SAMPLES)))
    for a in range(0, n, step):
        b = min(n, a + step)
        t = T[a:b]
        m = b - a
        AB = np.empty((2 * H, m, R), dtype=np.float32)  # A_1..A_H, then B_1..B_H
        for h in range(H):
            ab = t[:, P + 2 * P * h:P + 2 * P * (h + 1)] @ W[h]  # (m, 2R)
            AB[h], AB[H + h] = ab[:, :R], ab[:, R:]
        # One 2-D product for every (row, query) pair and shift, shifts first so
        # that the maximum runs over rows of a contiguous array (6× faster than
        # over its last, short axis).
        c = (_SHIFT_TRIG_T @ AB.reshape(2 * H, m * R)).max(axis=0).reshape(m, R)  # (S, m·R) -> (m, R)
        c += t[:, :P] @ QdcT
        np.minimum(c, 1.0, out=c)
        c -= 1.0
        c *= 1.0 / sigma
        if log:  # (min(c, 1) - 1) / σ, as the compiled kernel returns it
            out[:, a:b] = c.T
        else:
            np.exp(c, out=out[:, a:b].T)
    return out.T


# ---------------------------------------------------------------- "eros"
def similarity(feats, row: int, measure: str = "eros") -> np.ndarray:
    """``Sim`` of segment ``row`` against every segment: ``(N,) float32`` in [0, 1]."""
    if _check(measure) == "moves":
        return similarity_rows(feats, [row], measure)[:, 0]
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


def _eros_part(feats, part: str, rows=None) -> tuple[np.ndarray, np.ndarray]:
    """Eros signatures cut to ``part``'s links: each eigen direction cut to the
    part and scaled to unit length, its weight ``λ̂_k |u_k|P|²`` (the part's
    share of that direction's variance) normalised to sum 1 again: ``V (N, K,
    D_P)``, ``W (N, K)``. *Our approximation:* the exact Eros of the part would
    need the covariance of the part's own pose vectors, which is not stored;
    for the paper's measure on a small library this is close (the part's top
    directions are where the cut directions keep most variance). A pass over
    the eigen data per call (of ``rows`` only, when given)."""
    cols = np.isin(np.arange(feats.eig_vecs.shape[2]) // 3, PART_LINKS[part])
    V = feats.eig_vecs[:, :, cols] if rows is None else feats.eig_vecs[rows][:, :, cols]
    vals = feats.eig_vals if rows is None else feats.eig_vals[rows]
    energy = np.einsum("nkd,nkd->nk", V, V)
    length = np.sqrt(energy)
    V = np.divide(V, length[:, :, None], out=np.zeros_like(V), where=length[:, :, None] > 0)
    W = vals * energy
    total = W.sum(axis=1, keepdims=True)
    W = np.divide(W, total, out=np.zeros_like(W), where=total > 0)
    return V.astype(np.float32), W.astype(np.float32)


def similarity_rows(feats, rows, measure: str = "eros", *, compiled: bool = True,
                    part: str = WHOLE_BODY) -> np.ndarray:
    """``Sim`` of every library segment against each of ``rows``: ``(N, R) float32``.

    A single pass over the feature memory for all ``R`` rows together; this is
    what the search uses to fold a page of picks and new good marks into its
    running minimum and maximum. ``compiled`` as for :func:`similarity_matrix`.
    ``part`` (``BODY_PARTS``): ``Sim`` on that body part's links only (a mark
    on the arms and upper body, or on the legs and hips).
    """
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    n = len(feats.traj) if _check(measure) == "moves" else len(feats.eig_vecs)
    _check_part(part)
    if len(rows) == 0:
        return np.zeros((n, 0), dtype=np.float32)
    if measure == "moves":
        out = _moves(feats, None, rows, compiled, part)  # in (0, 1] by construction
    else:
        V, W = (feats.eig_vecs, feats.eig_vals) if part == WHOLE_BODY else _eros_part(feats, part)
        out = _eros(V, W, V[rows], W[rows])
        np.clip(out, 0.0, 1.0, out=out)
    out[rows, np.arange(len(rows))] = 1.0
    return out


def similarity_matrix(feats, rows_a, rows_b, measure: str = "eros", *, compiled: bool = True,
                      part: str = WHOLE_BODY) -> np.ndarray:
    """``Sim`` between two sets of segments: ``(A, B) float32`` in [0, 1].

    ``compiled=False`` keeps "moves" to numpy even on a large library, for a
    caller that must not wait for the kernel's first compile (a session's
    first page: ``SearchSession`` passes ``k > 0``). ``part`` as for
    :func:`similarity_rows`."""
    rows_a = np.asarray(rows_a, dtype=np.int64).reshape(-1)
    rows_b = np.asarray(rows_b, dtype=np.int64).reshape(-1)
    _check_part(part)
    if _check(measure) == "moves":
        sim = _moves(feats, rows_a, rows_b, compiled, part)
    elif part == WHOLE_BODY:
        V, W = feats.eig_vecs, feats.eig_vals
        sim = _eros(V[rows_a], W[rows_a], V[rows_b], W[rows_b])
    else:
        (Va, Wa), (Vb, Wb) = _eros_part(feats, part, rows_a), _eros_part(feats, part, rows_b)
        sim = _eros(Va, Wa, Vb, Wb)
    np.clip(sim, 0.0, 1.0, out=sim)
    sim[rows_a[:, None] == rows_b[None, :]] = 1.0
    return sim


def dissimilarity_matrix(feats, rows_a, rows_b, measure: str = "eros") -> np.ndarray:
    """``D = 1 - Sim`` between two sets of segments, ``(A, B)``."""
    return 1.0 - similarity_matrix(feats, rows_a, rows_b, measure)


def mean_pairwise_dissimilarity(feats, rows, measure: str = "eros") -> float:
    """The paper's eq. 9: mean of ``D`` over the pairs of a page, ``(2/(n(n-1))) Σ_{i<j} D``.

    For a page of 6 this is ``(1/15) Σ_{i<j} D(m_i, m_j)``. NaN for fewer than 2 rows.
    """
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    n = len(rows)
    if n < 2:
        return float("nan")
    Dm = dissimilarity_matrix(feats, rows, rows, measure)
    iu = np.triu_indices(n, 1)
    return float(Dm[iu].mean())


# ---------------------------------------------------------------- choosing one
def first_max(block) -> tuple[np.ndarray, np.ndarray]:
    """Each row's largest value of ``block (N, g)`` and its column, the first on
    ties (as ``np.argmax``), a column at a time: for the column-major blocks the
    compiled kernel returns this is many times faster than ``argmax(axis=1)``."""
    best = block[:, 0].copy()
    arg = np.zeros(len(block), dtype=np.int64)
    for j in range(1, block.shape[1]):
        np.copyto(arg, j, where=block[:, j] > best)
        np.maximum(best, block[:, j], out=best)
    return arg, best


def column_max(block) -> np.ndarray:
    """Each row's largest value of ``block (N, g)``, a column at a time (see
    :func:`first_max`)."""
    best = block[:, 0].copy()
    for j in range(1, block.shape[1]):
        np.maximum(best, block[:, j], out=best)
    return best


MEASURES = ("moves", "eros")
DEFAULT_MEASURE = "moves"


def _check_part(part: str) -> str:
    if part not in BODY_PARTS:
        raise ValueError(f"unknown body part {part!r} (one of {', '.join(BODY_PARTS)})")
    return part


def _check(measure: str) -> str:
    if measure not in MEASURES:
        raise ValueError(f"unknown similarity measure {measure!r} (one of {', '.join(MEASURES)})")
    return measure


def pair_similarity(feats, rows_a, rows_b) -> np.ndarray:
    """"moves" ``Sim`` of the pairs ``(rows_a[i], rows_b[i])``: ``(P,) float32`` in (0, 1]
    (the move map's neighbour lists; the same shifts as :func:`similarity_matrix`,
    without computing the ``A × B`` block of which only the diagonal is wanted)."""
    rows_a = np.asarray(rows_a, dtype=np.int64).reshape(-1)
    rows_b = np.asarray(rows_b, dtype=np.int64).reshape(-1)
    P, H = TRAJ_POSE_DIM, TRAJ_HARMONICS
    out = np.empty(len(rows_a), dtype=np.float32)
    step = 1 << 15
    for a in range(0, len(rows_a), step):
        ta, tb = feats.traj[rows_a[a:a + step]], feats.traj[rows_b[a:a + step]]
        ha, hb = ta[:, P:].reshape(-1, H, 2, P), tb[:, P:].reshape(-1, H, 2, P)
        A = np.einsum("nhp,nhp->nh", ha[:, :, 0], hb[:, :, 0]) + np.einsum("nhp,nhp->nh", ha[:, :, 1], hb[:, :, 1])
        B = np.einsum("nhp,nhp->nh", ha[:, :, 1], hb[:, :, 0]) - np.einsum("nhp,nhp->nh", ha[:, :, 0], hb[:, :, 1])
        c = (A @ _SHIFT_COS.T + B @ _SHIFT_SIN.T).max(axis=1) + np.einsum("np,np->n", ta[:, :P], tb[:, :P])
        out[a:a + step] = np.exp((np.minimum(c, 1.0) - 1.0) / MOVES_SIGMA)
    out[rows_a == rows_b] = 1.0
    return out
