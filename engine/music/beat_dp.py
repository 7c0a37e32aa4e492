"""Ellis's dynamic-programming beat tracker, step for step as librosa 0.11's
``librosa.beat.beat_track(onset_envelope=..., bpm=..., units="frames")`` runs it, in numpy.

Why not librosa itself: importing ``librosa.beat`` compiles its numba kernels again in
every new process (7-8 s of CPU, 30 s and more with an empty numba cache), for a
programme that numpy runs in milliseconds. ``tests/test_beat_dp.py`` keeps this port
equal to librosa's output (librosa stays a test-only reference).

The steps (D. P. W. Ellis, "Beat tracking by dynamic programming", JNMR 2007):

1. the onset envelope divided by its standard deviation (ddof 1);
2. a local score: at each frame, the envelope weighted by a Gaussian of
   ±``fpb`` frames (sigma ``fpb / 32``), ``fpb`` = frames per beat at that frame's
   tempo, rounded. As in librosa, frame 0 of the envelope never enters the sum;
3. the programme: ``cum[i] = local[i] + max_loc (cum[loc] - tightness *
   log((i - loc) / fpb)^2)`` over ``loc`` from ``i - round(fpb / 2)`` down to
   ``i - 2 fpb``; ties go to the nearest ``loc``. Until the local score first
   reaches 1 % of its maximum a frame has no predecessor;
4. the last beat: the last local maximum of ``cum`` at least half the median of
   its local maxima; the beats are read back along the predecessors;
5. trimming: frames at either end whose local score is at most half the RMS of
   the beats' smoothed local scores (Hann of 5) lose their beat (``trim=False``:
   only those at zero).

Because ``cum[i]`` reads only ``cum`` at least ``round(fpb / 2)`` frames back, the
programme runs on blocks of that many frames at once, not frame by frame.
"""
from __future__ import annotations

import numpy as np


def beat_frames(onset: np.ndarray, bpm, frame_rate: float, *, tightness: float = 100.0,
                trim: bool = True) -> np.ndarray:
    """Beat frame indices (B,) int of an onset envelope ``onset (T,)``.

    ``bpm``: one tempo, or one per frame ``(T,)`` (a tempo curve); ``frame_rate``:
    frames per second of the envelope (``sr / hop``). Raises ValueError on a tempo
    that is not positive or a curve of the wrong length.
    """
    onset = np.asarray(onset)
    if onset.ndim != 1:
        raise ValueError(f"onset must be one envelope (T,), not shape {onset.shape}")
    if not onset.any():
        return np.zeros(0, dtype=int)
    bpm = np.atleast_1d(np.asarray(bpm, dtype=np.float64))
    if np.any(bpm <= 0):
        raise ValueError(f"bpm must be strictly positive, not {bpm.min()}")
    if tightness <= 0:
        raise ValueError("tightness must be strictly positive")
    if bpm.shape != (1,) and bpm.shape != onset.shape:
        raise ValueError(f"bpm of shape {bpm.shape} does not match the onset envelope's {onset.shape}")
    fpb = np.round(frame_rate * 60.0 / bpm)
    if np.any(fpb < 1):
        raise ValueError(f"bpm {bpm.max()} is more than one beat a frame")
    fpb = np.broadcast_to(fpb, onset.shape)
    local = _local_score(_normalised(onset), fpb)
    backlink, cum = _programme(local, fpb, float(np.float32(tightness)))
    beats = np.zeros(len(onset), dtype=bool)
    n = _last_beat(cum)
    while n >= 0:
        beats[n] = True
        n = backlink[n]
    return np.flatnonzero(_trimmed(local, beats, trim))


def _normalised(onset: np.ndarray) -> np.ndarray:
    """The envelope over its standard deviation (ddof 1), in its own dtype, as librosa."""
    tiny = np.finfo(onset.dtype).tiny if np.issubdtype(onset.dtype, np.floating) else np.finfo(np.float32).tiny
    return onset / (onset.std(ddof=1) + tiny)


def _local_score(x: np.ndarray, fpb: np.ndarray) -> np.ndarray:
    """(T,) float64: at frame i, sum over k of w[k] * x[i + f - k], w the Gaussian of
    2f + 1 taps for f = fpb[i]; only indices 1..T-1 of x (librosa leaves frame 0 out).
    The terms are added in librosa's order (k ascending), one vector operation per tap."""
    T = len(x)
    xs = np.zeros(T, dtype=np.float64)
    xs[1:] = x[1:]
    out = np.zeros(T, dtype=np.float64)
    for f in np.unique(fpb):
        rows = np.flatnonzero(fpb == f)
        w = np.exp(-0.5 * (np.arange(-f, f + 1) * 32.0 / f) ** 2)
        f = int(f)
        acc = np.zeros(len(rows), dtype=np.float64)
        for k in range(2 * f + 1):
            src = rows + f - k
            ok = (src >= 0) & (src < T)
            acc[ok] += w[k] * xs[src[ok]]
        out[rows] = acc
    return out


def _programme(local: np.ndarray, fpb: np.ndarray, tightness: float) -> tuple[np.ndarray, np.ndarray]:
    """The dynamic programme: ``(backlink (T,) int, cumulative score (T,) float64)``."""
    T = len(local)
    half = np.round(fpb / 2).astype(np.int64)  # nearest predecessor, frames back (round half to even, as librosa)
    far = (2 * fpb).astype(np.int64)  # farthest predecessor, frames back
    dmax = int(far.max())
    lags = np.arange(1, dmax + 1)
    # the penalty of each lag for each distinct tempo, +inf outside [half, far]
    kinds, kind_of = np.unique(fpb, return_inverse=True)
    penalty = np.full((len(kinds), dmax), np.inf)
    for j, f in enumerate(kinds):
        h, d = int(np.round(f / 2)), int(2 * f)
        penalty[j, h - 1:d] = tightness * (np.log(lags[h - 1:d]) - np.log(f)) ** 2
    cum = np.zeros(T, dtype=np.float64)
    backlink = np.full(T, -1, dtype=np.int64)
    step = max(1, int(half.min()))  # frames whose predecessors all lie before the block
    for i0 in range(0, T, step):
        i = np.arange(i0, min(T, i0 + step))
        loc = i[:, None] - lags[None, :]  # (m, dmax), nearest first
        score = np.where(loc >= 0, cum[np.maximum(loc, 0)], -np.inf) - penalty[kind_of[i]]
        best = np.argmax(score, axis=1)  # the first maximum: the nearest predecessor on a tie
        best_score = score[np.arange(len(i)), best]
        found = np.isfinite(best_score)
        cum[i] = local[i] + np.where(found, best_score, 0.0)
        backlink[i] = np.where(found, loc[np.arange(len(i)), best], -1)
    # no predecessor before the first frame whose local score reaches 1 % of the maximum
    started = np.flatnonzero(local >= 0.01 * local.max())
    backlink[:started[0] if len(started) else T] = -1
    return backlink, cum


def _last_beat(cum: np.ndarray) -> int:
    """The last local maximum of ``cum`` at least half the median of its local maxima
    (the last frame when there is none)."""
    peak = np.zeros(len(cum), dtype=bool)
    peak[1:-1] = (cum[1:-1] > cum[:-2]) & (cum[1:-1] >= cum[2:])
    if len(cum) > 1:
        peak[-1] = cum[-1] > cum[-2]
    if not peak.any():
        return len(cum) - 1
    good = np.flatnonzero(peak & (cum >= 0.5 * np.median(cum[peak])))
    return int(good[-1]) if len(good) else len(cum) - 1


def _trimmed(local: np.ndarray, beats: np.ndarray, trim: bool) -> np.ndarray:
    """``beats`` without the weak ones at either end: frames from each end whose local
    score is at most half the RMS of the beats' Hann-smoothed local scores
    (``trim=False``: at most 0). librosa's smoothing keeps two samples of the
    convolution's tail, and so does this."""
    out = beats.copy()
    if trim:
        smooth = np.convolve(local[beats], np.hanning(5))[2:len(local) + 2]
        threshold = 0.5 * float(np.sqrt(np.mean(smooth ** 2)))
    else:
        threshold = 0.0
    weak = local <= threshold
    if weak.all():
        out[:] = False
        return out
    out[:int(np.argmin(weak))] = False  # the leading run of weak frames
    tail = int(np.argmin(weak[::-1]))
    if tail:
        out[len(local) - tail:] = False
    return out
