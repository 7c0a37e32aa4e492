"""A song's bars: its beats counted in fours from the downbeat, and each bar's intensity.

Bars
    4 beats a bar. The downbeat phase is the one (of 4) whose beats carry the
    most low-frequency (< 200 Hz, kick and bass) energy plus broadband energy
    (both in the 100 ms after the beat) plus harmonic change (chroma of the beat
    against the beat before: chords change on downbeats, which decides
    four-on-the-floor music), each divided by its mean over the beats.
    Beats in leading/trailing silence are dropped first, so a song that starts
    with silence or a pickup never starts its first bar in the silence. An
    intro with no onsets to track (a pad before the drums) gets no bars either;
    the first-downbeat override can start the grid there (the gap is filled
    with evenly spaced beats).
Intensity (SPEC §3)
    ``bar_intensity`` is the RMS of the mono 22050 Hz signal over each bar;
    ``bar_intensity_norm`` is its **rank** normalisation to [0, 1] over the bars
    of the song (ties share their mean rank; one bar gives 0.5) — the same kind
    of normalisation the motion side uses, so ``rel = 1 - |a - b|`` compares ranks.
"""
from __future__ import annotations

import numpy as np

from engine.music.audio import HOP
from engine.music.beat_tracking import FRAME, window_sum

BEATS_PER_BAR = 4


def _hop_rms(hop_sumsq: np.ndarray) -> np.ndarray:
    return np.sqrt(hop_sumsq / HOP)


def _audible(times: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    """(len(times),) bool: is there sound in the 150 ms from each time (no more than
    45 dB below the song's loud level, its 95th-percentile hop RMS)?"""
    rms = _hop_rms(hop_sumsq)
    thresh = np.percentile(rms, 95) * 10 ** (-45 / 20)
    w = max(1, int(round(0.15 / FRAME)))
    starts = np.clip((np.asarray(times) / FRAME).astype(int), 0, len(rms) - 1)
    return np.array([rms[s:s + w].max() > thresh for s in starts], dtype=bool)


def drop_silent_beats(beats: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    """Remove leading/trailing beats that sit in silence (see ``_audible``)."""
    if len(beats) == 0 or len(hop_sumsq) == 0:
        return beats
    audible = _audible(beats, hop_sumsq)
    if not audible.any():
        return beats[:0]
    first, last = int(np.argmax(audible)), len(audible) - 1 - int(np.argmax(audible[::-1]))
    return beats[first:last + 1]


def _harmonic_change(beats: np.ndarray, chroma: np.ndarray) -> np.ndarray:
    """(B,) 1 - cosine between the mean chroma of the beat starting at each beat and
    of the beat before it (chords tend to change on downbeats); the first beat gets
    the mean of the others."""
    n = len(beats)
    if n < 3 or len(chroma) == 0:
        return np.ones(n)
    f = np.clip(np.round(beats / FRAME).astype(int), 0, len(chroma) - 1)
    ends = np.r_[f[1:], min(len(chroma), f[-1] + max(1, int(np.median(np.diff(f)))))]
    ends = np.minimum(np.maximum(ends, f + 1), len(chroma))
    c = np.concatenate([np.zeros((1, chroma.shape[1])), np.cumsum(chroma, axis=0, dtype=np.float64)])
    seg = (c[ends] - c[f]) / np.maximum(ends - f, 1)[:, None]
    seg /= np.linalg.norm(seg, axis=1, keepdims=True) + 1e-12
    change = np.empty(n)
    change[1:] = 1.0 - np.sum(seg[1:] * seg[:-1], axis=1)
    change[0] = change[1:].mean()
    return change


def downbeat_phase(beats: np.ndarray, low_energy: np.ndarray, hop_sumsq: np.ndarray,
                   chroma: np.ndarray | None = None) -> int:
    """Index (0..3) of the first downbeat among ``beats``: the phase whose beats carry the
    most low-frequency (< 200 Hz) energy, broadband energy (both over the 100 ms after
    the beat) and harmonic change (chroma), each divided by its mean over all beats."""
    if len(beats) < BEATS_PER_BAR:
        return 0
    starts = np.round(beats / FRAME).astype(int)
    width = max(1, int(round(0.1 / FRAME)))
    cues = [window_sum(low_energy, starts, width), window_sum(hop_sumsq, starts, width)]
    if chroma is not None:
        cues.append(_harmonic_change(beats, chroma))
    score = np.zeros(len(beats))
    for v in cues:
        m = v.mean()
        if m > 0:
            score += v / m
    n_bars = len(beats) // BEATS_PER_BAR
    # compare the phases over the same number of whole bars
    usable = (len(beats) - (BEATS_PER_BAR - 1)) // BEATS_PER_BAR
    per_phase = [score[p::BEATS_PER_BAR][:max(1, min(n_bars, usable))].mean() for p in range(BEATS_PER_BAR)]
    return int(np.argmax(per_phase))


def split_bars(beats: np.ndarray, first: int, duration: float) -> np.ndarray:
    """(N, 5) beats of each whole bar from beat index ``first`` plus the bar's end."""
    n = (len(beats) - first) // BEATS_PER_BAR
    if n <= 0:
        return np.zeros((0, BEATS_PER_BAR + 1))
    ext = list(beats[first:first + n * BEATS_PER_BAR + 1])
    if len(ext) == n * BEATS_PER_BAR:  # the last bar's end: one more beat interval, within the song
        ext.append(min(ext[-1] + (ext[-1] - ext[-2]), duration))
    ext = np.asarray(ext)
    idx = np.arange(n)[:, None] * BEATS_PER_BAR + np.arange(BEATS_PER_BAR + 1)[None, :]
    bb = ext[idx]
    if bb[-1, -1] <= bb[-1, -2]:  # a last bar with no room left is no bar
        bb = bb[:-1]
    return bb


def _rankdata(x: np.ndarray) -> np.ndarray:
    """Ranks from 1, ties sharing their mean rank (scipy.stats.rankdata's "average",
    without importing scipy.stats, which costs a start-up more than a second)."""
    x = np.asarray(x)
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(len(x), dtype=np.float64)
    ranks[order] = np.arange(1, len(x) + 1)
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse.ravel(), weights=ranks)
    return sums[inverse.ravel()] / counts[inverse.ravel()]


def rank_norm(x: np.ndarray) -> np.ndarray:
    if len(x) == 0:
        return np.zeros(0)
    if len(x) == 1:
        return np.array([0.5])
    return (_rankdata(x) - 1) / (len(x) - 1)


def bar_rms(bar_beats: np.ndarray, hop_sumsq: np.ndarray) -> np.ndarray:
    csum = np.concatenate([[0.0], np.cumsum(hop_sumsq)])
    a = np.clip(np.round(bar_beats[:, 0] / FRAME).astype(int), 0, len(hop_sumsq))
    b = np.clip(np.round(bar_beats[:, -1] / FRAME).astype(int), 0, len(hop_sumsq))
    b = np.maximum(b, a + 1)
    b = np.minimum(b, len(hop_sumsq))
    n = np.maximum(b - a, 1) * HOP
    return np.sqrt(np.maximum(csum[b] - csum[a], 0.0) / n)
