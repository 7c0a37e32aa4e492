"""The "moves" cosine of many library rows against a few queries, compiled (numba).

``engine.search.similarity`` defines the measure; this module only computes its
inner part faster for large libraries: for every row ``t`` of the library and
every query ``q`` (both ``TRAJ_DIM = 432`` float32: the mean pose, then real
and imaginary parts of four harmonics, 48 numbers each),

    c(t, q) = max_s  dc + Σ_h (A_h cos θ_hs + B_h sin θ_hs)

over the nine shifts ``s`` of ``similarity._SHIFTS``, with ``dc = ⟨t_0, q_0⟩``,
``A_h = ⟨t_h^re, q_h^re⟩ + ⟨t_h^im, q_h^im⟩``, ``B_h = ⟨t_h^im, q_h^re⟩ −
⟨t_h^re, q_h^im⟩``, returned as ``log Sim = (min(c, 1) − 1) / σ``: the same
numbers as ``similarity._moves_numpy`` before its ``exp`` (to float32
rounding; ``tests/test_search.py`` compares them).

*Why a kernel:* numpy does this as skinny matrix products (six queries
against 100,000 rows), where OpenBLAS runs at a fraction of its speed and the
shifts need temporaries larger than the library's block. Here each library
row is read once, for six queries at a time (their 12 running sums per
harmonic stay in registers), and the nine shifts are folded as five: shifts
``±s`` share their cosine part and differ in the sign of their sine part, so
``max(c_s, c_−s) = P_s + |M_s|``.

*When:* numba is a dependency of librosa, so it is always installed, but
importing it costs about 0.4 s and a first compile about 3 s (cached after
that, in ``__pycache__`` or numba's user cache). ``engine.search.similarity`` uses
the kernel only for large libraries, and :func:`warm` lets a caller start the
import and compile on a background thread before the first search press.
"""
from __future__ import annotations

import os
import threading

import numpy as np

GROUP = 6  # queries per pass over the library: a page of six

_lock = threading.Lock()  # held while compiling: a caller that needs the kernel waits
_start_lock = threading.Lock()
_kernel = None
_failed = False
_warming: threading.Thread | None = None


def available() -> bool:
    """Whether the compiled kernel can be used (importing and compiling it if needed).

    Not when numba is told to compile for a generic CPU (``NUMBA_CPU_NAME``, as
    the packaged program does so that its shipped cache suits any x86-64):
    without AVX2 and FMA the kernel is no faster than numpy (117 ms against a
    100 ms numpy press on 100,000 moves, measured)."""
    return available_cheaply() and _get() is not None


def warm() -> None:
    """Import numba and compile (or load from the cache) the kernel on a daemon
    thread, so that the first large search press does not wait for it. Calls
    after the first do nothing."""
    global _warming
    if not available_cheaply():
        return
    with _start_lock:  # not _lock, which the warm-up holds while it compiles
        if _warming is not None or _kernel is not None:
            return
        _warming = threading.Thread(target=_get, name="moves-kernel-warm", daemon=True)
        _warming.start()


def available_cheaply() -> bool:
    """:func:`available` as far as it can be told without importing numba."""
    return os.environ.get("NUMBA_CPU_NAME", "host") in ("", "host") and not _failed


def _get():
    global _kernel, _failed
    with _lock:
        if _kernel is None and not _failed:
            try:
                _kernel = _compile()
            except Exception:  # noqa: BLE001 - no numba, or it cannot compile here: numpy does the work
                _failed = True
        return _kernel


def _compile():
    from numba import njit

    kernel = njit(fastmath=True, nogil=True, boundscheck=False, cache=True)(_log_sims_group)
    t = np.zeros((1, 432), np.float32)
    kernel(t, np.zeros((GROUP, 432), np.float32), np.zeros((8, 5), np.float32), np.float32(1.0), 0,
           np.zeros((GROUP, 1), np.float32))
    return kernel


def log_sims(T, Q, sigma: float, trig, symmetric: bool = False) -> np.ndarray:
    """``(min(c, 1) − 1) / sigma`` of every row of ``T (n, 432)`` against every
    row of ``Q (R, 432)`` (the log of "moves" Sim): ``(n, R) float32``, stored
    column by column (Fortran order, so that a column is contiguous).
    ``symmetric``: ``Q`` is ``T`` (a sample against itself), so only half the
    pairs are computed and the rest mirrored. The kernel must be :func:`available`."""
    kernel = _get()
    T = np.ascontiguousarray(T, dtype=np.float32)
    Q = T if symmetric else np.asarray(Q, dtype=np.float32)
    n, R = len(T), len(Q)
    trig = np.ascontiguousarray(trig, dtype=np.float32)
    assert trig.shape == (8, 5), "the kernel is written for four harmonics and shifts 0, ±1/8 ... ±1/2 beat"
    inv_sigma = np.float32(1.0 / sigma)
    out = np.empty((R, n), dtype=np.float32)
    part = out if R == GROUP else np.empty((GROUP, n), dtype=np.float32)
    for a in range(0, R, GROUP):
        q = np.zeros((GROUP, Q.shape[1]), dtype=np.float32)  # a short last group is padded with zeros
        m = min(GROUP, R - a)
        q[:m] = Q[a:a + m]
        row0 = a if symmetric else 0  # rows before a: mirrored from earlier groups below
        kernel(T, q, trig, inv_sigma, row0, part)
        if part is not out:
            out[a:a + m, row0:] = part[:m, row0:]
    if symmetric:
        # out[q, i] was computed for every i from q's group on; one value per pair
        # is kept (i >= q), so that the matrix is exactly symmetric.
        below = np.arange(n)[None, :] < np.arange(R)[:, None]
        out[below] = out.T[below]
    return out.T


def _log_sims_group(T, Q, trig, inv_sigma, row0, out):
    """``out (6, n)``: ``(min(c, 1) − 1) · inv_sigma`` of each row of ``T`` from
    ``row0`` on against the six rows of ``Q`` (``out[:, :row0]`` is left as it is).

    Written out per query so that the twelve sums of a harmonic are plain
    locals (registers) and the loop over the 48 components vectorises."""
    n = T.shape[0]
    A = np.zeros((6, 4), np.float32)  # A_1..4 and B_1..4 per query
    B = np.zeros((6, 4), np.float32)
    for i in range(row0, n):
        d0 = d1 = d2 = d3 = d4 = d5 = np.float32(0.0)
        for k in range(48):
            x = T[i, k]
            d0 += x * Q[0, k]
            d1 += x * Q[1, k]
            d2 += x * Q[2, k]
            d3 += x * Q[3, k]
            d4 += x * Q[4, k]
            d5 += x * Q[5, k]
        for h in range(4):
            b = 48 + 96 * h
            a0 = a1 = a2 = a3 = a4 = a5 = np.float32(0.0)
            c0 = c1 = c2 = c3 = c4 = c5 = np.float32(0.0)
            for k in range(48):
                re = T[i, b + k]
                im = T[i, b + 48 + k]
                qr, qi = Q[0, b + k], Q[0, b + 48 + k]
                a0 += re * qr + im * qi
                c0 += im * qr - re * qi
                qr, qi = Q[1, b + k], Q[1, b + 48 + k]
                a1 += re * qr + im * qi
                c1 += im * qr - re * qi
                qr, qi = Q[2, b + k], Q[2, b + 48 + k]
                a2 += re * qr + im * qi
                c2 += im * qr - re * qi
                qr, qi = Q[3, b + k], Q[3, b + 48 + k]
                a3 += re * qr + im * qi
                c3 += im * qr - re * qi
                qr, qi = Q[4, b + k], Q[4, b + 48 + k]
                a4 += re * qr + im * qi
                c4 += im * qr - re * qi
                qr, qi = Q[5, b + k], Q[5, b + 48 + k]
                a5 += re * qr + im * qi
                c5 += im * qr - re * qi
            A[0, h], A[1, h], A[2, h], A[3, h], A[4, h], A[5, h] = a0, a1, a2, a3, a4, a5
            B[0, h], B[1, h], B[2, h], B[3, h], B[4, h], B[5, h] = c0, c1, c2, c3, c4, c5
        # Shift 0, then ±s together: P_s + |M_s|.
        for r in range(6):
            dc = (d0, d1, d2, d3, d4, d5)[r]
            best = dc + A[r, 0] + A[r, 1] + A[r, 2] + A[r, 3]
            for s in range(1, 5):  # a literal count: the loop unrolls
                p = dc + A[r, 0] * trig[0, s] + A[r, 1] * trig[1, s] + A[r, 2] * trig[2, s] + A[r, 3] * trig[3, s]
                m = B[r, 0] * trig[4, s] + B[r, 1] * trig[5, s] + B[r, 2] * trig[6, s] + B[r, 3] * trig[7, s]
                best = max(best, p + abs(m))
            out[r, i] = (min(best, np.float32(1.0)) - np.float32(1.0)) * inv_sigma
