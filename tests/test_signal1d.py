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
