"""One-dimensional signal helpers the editor's start needs, written out in numpy.

``scipy.signal`` and ``scipy.ndimage`` cost a start 1.5 s and 0.4 s to import,
and generating the demo's first dance needs only these two small pieces of
them. Both give scipy's own numbers (``tests/test_signal1d.py`` holds them to
``scipy.signal.argrelextrema`` and ``scipy.ndimage.gaussian_filter1d``).

And the one ramp every blend of the engine eases by (:func:`smootherstep`).
"""
from __future__ import annotations

import numpy as np


def smootherstep(u):
    """The quintic ramp from 0 to 1 over ``u`` in [0, 1] (clipped outside), flat to the second
    derivative at both ends, so a blend by it adds no jerk spike where it starts or stops; its
    peak speed is 15/8 of its mean. Every blend of the engine eases by it (the lock's ramps, a
    join's drift pull, the steps' dips and give-backs, the tethers' fade)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6 * u - 15) + 10)


def relative_minima(x: np.ndarray, order: int = 1) -> np.ndarray:
    """Indices ``i`` of a 1-D ``x`` with ``x[i]`` below every value within ``order``
    samples on both sides (the ends compared with themselves, so never minima):
    ``scipy.signal.argrelextrema(x, np.less, order=order)[0]``."""
    x = np.asarray(x)
    n = len(x)
    if order < 1:
        raise ValueError("order must be at least 1")
    locs = np.arange(n)
    keep = np.ones(n, dtype=bool)
    for shift in range(1, order + 1):
        keep &= x < x[np.minimum(locs + shift, n - 1)]
        keep &= x < x[np.maximum(locs - shift, 0)]
        if not keep.any():
            break
    return np.nonzero(keep)[0]


def gaussian_smooth(x: np.ndarray, sigma: float, axis: int = 0, truncate: float = 4.0) -> np.ndarray:
    """``x`` smoothed along ``axis`` by a Gaussian of ``sigma`` samples, the edges
    extended with their end values: ``scipy.ndimage.gaussian_filter1d(x, sigma,
    axis, mode="nearest")``, summed in the same order."""
    x = np.asarray(x, dtype=np.float64)
    radius = int(truncate * float(sigma) + 0.5)
    taps = np.arange(-radius, radius + 1)
    w = np.exp(-0.5 / (float(sigma) * float(sigma)) * taps ** 2)
    w = w / w.sum()
    moved = np.moveaxis(x, axis, 0)
    n = moved.shape[0]
    if n == 0 or radius == 0:
        return x.copy()
    idx = np.clip(np.arange(-radius, n + radius), 0, n - 1)
    padded = moved[idx]
    out = padded[radius:radius + n] * w[radius]
    for j in range(radius, 0, -1):
        out += (padded[radius - j:radius - j + n] + padded[radius + j:radius + j + n]) * w[radius - j]
    return np.moveaxis(out, 0, axis)


def find_peaks(x: np.ndarray, *, min_prominence: float, distance: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Peaks of a 1-D ``x`` at least ``distance`` samples apart (the higher kept)
    that stand ``min_prominence`` above their surroundings, and their
    prominences: ``scipy.signal.find_peaks(x, prominence=min_prominence,
    distance=distance)`` and its ``"prominences"``.

    A peak is a sample, or the middle of a flat run, higher than both
    neighbours. Its prominence is its height above the higher of the lowest
    points between it and the nearest higher sample on each side (or the end).
    """
    x = np.asarray(x, dtype=np.float64)
    peaks = _local_maxima(x)
    if distance > 1 and len(peaks) > 1:
        peaks = peaks[_apart(peaks, x[peaks], distance)]
    prominence = _prominences(x, peaks)
    keep = prominence >= min_prominence
    return peaks[keep], prominence[keep]


def _local_maxima(x: np.ndarray) -> np.ndarray:
    """Samples higher than both neighbours; of a flat top, its middle (rounded down)."""
    n = len(x)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    starts = np.concatenate([[0], np.nonzero(x[1:] != x[:-1])[0] + 1])  # runs of equal values
    ends = np.concatenate([starts[1:] - 1, [n - 1]])
    inner = (starts >= 1) & (ends <= n - 2)
    starts, ends = starts[inner], ends[inner]
    top = (x[starts - 1] < x[starts]) & (x[ends + 1] < x[ends])
    return ((starts[top] + ends[top]) // 2).astype(np.intp)


def _apart(peaks: np.ndarray, height: np.ndarray, distance: float) -> np.ndarray:
    """Which peaks to keep so that none is closer than ``distance`` to a higher kept one
    (highest first; ties in the order numpy's ``argsort`` gives, as scipy's)."""
    gap = np.ceil(distance)
    keep = np.ones(len(peaks), dtype=bool)
    for j in np.argsort(height)[::-1]:
        if not keep[j]:
            continue
        k = j - 1
        while k >= 0 and peaks[j] - peaks[k] < gap:
            keep[k] = False
            k -= 1
        k = j + 1
        while k < len(peaks) and peaks[k] - peaks[j] < gap:
            keep[k] = False
            k += 1
    return keep


def _prominences(x: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """Each peak's height above the higher of its two bases (the lowest points
    between it and the nearest strictly higher sample on each side, or the end).

    Vectorised over the peaks with range tables (``_RangeTable``): how far each
    peak sees on each side is found by halving jumps, the bases by range minima;
    only comparisons and ``max``/``min``, so the numbers are scipy's exactly."""
    if not len(peaks):
        return np.zeros(0)
    n = len(x)
    highest, lowest = _RangeTable(x, np.maximum), _RangeTable(x, np.minimum)
    h = x[peaks]
    lo = peaks.copy()  # first sample of the run before the peak no higher than it
    hi = peaks + 1  # one past the last sample of the run after it
    for k in range(highest.levels - 1, -1, -1):
        step = 1 << k
        can = lo - step >= 0
        ok = can.copy()
        ok[can] = highest.table[k][lo[can] - step] <= h[can]
        lo[ok] -= step
        can = hi + step <= n
        ok = can.copy()
        ok[can] = highest.table[k][hi[can]] <= h[can]
        hi[ok] += step
    return h - np.maximum(lowest.query(lo, peaks), lowest.query(peaks, hi - 1))


class _RangeTable:
    """``table[k][i] = op(x[i : i + 2**k])`` for every ``k``: any range's ``op`` from two entries."""

    def __init__(self, x: np.ndarray, op):
        self.op = op
        self.table = [x]
        k = 1
        while (1 << k) <= len(x):
            prev, half = self.table[-1], 1 << (k - 1)
            self.table.append(op(prev[:-half], prev[half:]))
            k += 1
        self.levels = len(self.table)

    def query(self, first: np.ndarray, last: np.ndarray) -> np.ndarray:
        """``op(x[first : last + 1])`` for arrays of ranges (``first <= last``)."""
        k = np.frexp(last - first + 1)[1] - 1  # the largest 2**k within the range, exactly
        out = np.empty(len(first))
        for level in np.unique(k):
            sel = k == level
            t = self.table[level]
            out[sel] = self.op(t[first[sel]], t[last[sel] - (1 << level) + 1])
        return out
