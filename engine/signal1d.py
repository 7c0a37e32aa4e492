"""One-dimensional signal helpers the editor's start needs, written out in numpy.

``scipy.signal`` and ``scipy.ndimage`` cost a start 1.5 s and 0.4 s to import,
and generating the demo's first dance needs only these two small pieces of
them. Both give scipy's own numbers (``tests/test_signal1d.py`` holds them to
``scipy.signal.argrelextrema`` and ``scipy.ndimage.gaussian_filter1d``).
"""
from __future__ import annotations

import numpy as np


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
