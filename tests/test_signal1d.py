"""engine.signal1d against the scipy functions it stands in for (at a start, scipy.signal and
scipy.ndimage are not imported): the same indices, the same numbers, to the last bit."""
import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d
from scipy.signal import argrelextrema

from engine.signal1d import gaussian_smooth, relative_minima


def _signals(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for k in range(count):
        n = int(rng.integers(1, 300))
        x = rng.normal(size=n)
        if k % 3 == 0:
            x = np.round(x, 1)  # ties and plateaus
        yield rng, x


@pytest.mark.parametrize("order", [1, 2, 5, 12])
def test_relative_minima_are_argrelextrema(order):
    for _, x in _signals(order, 300):
        np.testing.assert_array_equal(relative_minima(x, order), argrelextrema(x, np.less, order=order)[0])
    flat = np.ones(20)
    assert len(relative_minima(flat, order)) == 0  # a plateau is no minimum, nor are the ends
    v = np.abs(np.arange(-5, 6)).astype(float)
    assert list(relative_minima(v, order)) == [5]


def test_gaussian_smooth_is_gaussian_filter1d_nearest():
    for rng, x in _signals(11, 400):
        sigma = float(rng.uniform(0.2, 6.0))
        np.testing.assert_array_equal(gaussian_smooth(x, sigma), gaussian_filter1d(x, sigma, mode="nearest"))
        y = rng.normal(size=(len(x), 4, 3))
        for axis in (0, 1):
            np.testing.assert_array_equal(gaussian_smooth(y, sigma, axis=axis),
                                          gaussian_filter1d(y, sigma, axis=axis, mode="nearest"))


@pytest.mark.parametrize("distance", [1.0, 1.5, 3.0, 10.0])
def test_find_peaks_is_scipys_with_prominence_and_distance(distance):
    from scipy.signal import find_peaks as scipy_find_peaks

    from engine.signal1d import find_peaks

    rng = np.random.default_rng(int(distance * 10))
    for k in range(400):
        n = int(rng.integers(0, 400))
        x = [rng.normal(size=n), np.round(rng.normal(size=n), 1), np.cumsum(rng.normal(size=n)),
             np.repeat(np.round(rng.normal(size=max(1, n // 4)), 1), 4)][k % 4]  # plateaus, ties, long slopes
        least = float(rng.uniform(0.0, 1.0))
        want, props = scipy_find_peaks(x, prominence=least, distance=distance)
        got, prominence = find_peaks(x, min_prominence=least, distance=distance)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(prominence, props["prominences"])
    flat_top = np.array([0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 1.0, 0.0])
    got, prominence = find_peaks(flat_top, min_prominence=0.5)
    assert list(got) == [3] and list(prominence) == [2.0]  # the middle of a flat top, rounded down
