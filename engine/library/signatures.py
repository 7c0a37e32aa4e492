"""The per-segment signatures both similarity measures compare (SPEC §3; the measures are in
:mod:`engine.search.similarity`).

- ``eigen_signature``: the top principal directions of a segment's poses (the paper's Eros);
- ``trajectory_signature``: the "moves" descriptor, the pose sampled through the segment's own
  four beats and kept to its first harmonics (``TRAJ_DIM`` floats, unit length);
- ``mirror_trajectory``: the same descriptor for the mirrored segments.

They are computed once per segment at import (:mod:`engine.library.features`) and stored in the library.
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


TRAJ_SAMPLES = 16  # per bar: 4 per beat
TRAJ_HARMONICS = 4  # of the bar: up to one cycle per beat
TRAJ_DC_WEIGHT = 1.0  # the mean pose, against the movement
TRAJ_POSE_DIM = 48  # 16 links × 3
TRAJ_DIM = TRAJ_POSE_DIM * (1 + 2 * TRAJ_HARMONICS)  # 432: mean pose, then (re, im) per harmonic


def trajectory_signature(poses, beat_frames, link_weights) -> np.ndarray:
    """The "moves" descriptor of one segment: ``(TRAJ_DIM,) float32``, unit length.

    ``poses (F, L, 3)``: the segment's body-frame unit link directions (L = 16);
    ``beat_frames (5,)``: its four beats and its end, in frames from its first
    frame (``[0] == 0``, ``[4] == F``); ``link_weights (L,)`` β. The poses are
    sampled at ``TRAJ_SAMPLES`` points spaced evenly *in beats* (linear
    interpolation between frames), each link scaled by ``sqrt(β_l)``, and
    reduced to the mean pose and the first ``TRAJ_HARMONICS`` harmonics of the
    bar (real and imaginary parts, ×√2 so the vector's length is the
    low-passed trajectory's RMS by Parseval).
    """
    poses = np.asarray(poses, dtype=np.float64)
    F = poses.shape[0]
    beats = np.asarray(beat_frames, dtype=np.float64).reshape(-1)
    if poses.ndim != 3 or poses.shape[1] * poses.shape[2] != TRAJ_POSE_DIM or len(beats) != 5 or F < 1:
        raise ValueError(f"trajectory_signature needs (F, 16, 3) poses and 5 beat frames, got {poses.shape}, "
                         f"{beats.shape}")
    u = np.arange(TRAJ_SAMPLES) * (4.0 / TRAJ_SAMPLES)
    f = np.clip(np.interp(u, np.arange(5.0), beats), 0.0, F - 1.0)
    i0 = np.floor(f).astype(np.int64)
    i1 = np.minimum(i0 + 1, F - 1)
    w = (f - i0)[:, None, None]
    x = poses[i0] * (1.0 - w) + poses[i1] * w  # (T, L, 3)
    x = (x * np.sqrt(np.asarray(link_weights, dtype=np.float64))[None, :, None]).reshape(TRAJ_SAMPLES, -1)
    spec = np.fft.rfft(x, axis=0)[: TRAJ_HARMONICS + 1] / TRAJ_SAMPLES  # (H+1, 48)
    out = np.concatenate([spec[0].real * TRAJ_DC_WEIGHT,
                          (np.sqrt(2.0) * np.stack([spec[1:].real, spec[1:].imag], axis=1)).reshape(-1)])
    n = np.linalg.norm(out)
    return (out / n if n > 0 else out).astype(np.float32)


def mirror_trajectory(traj, mirror_link) -> np.ndarray:
    """``traj (n, TRAJ_DIM)`` of the mirrored segments: every pose block has its
    links swapped by ``mirror_link`` and x negated (the mirror is one fixed
    orthogonal map of the pose, the same for every harmonic)."""
    t = np.asarray(traj, dtype=np.float32)
    n = t.shape[0]
    blocks = t.reshape(n, -1, len(mirror_link), 3)[:, :, mirror_link] * np.array([-1.0, 1.0, 1.0], np.float32)
    return np.ascontiguousarray(blocks.reshape(n, TRAJ_DIM), dtype=np.float32)
