"""The timeline's bar strip: locked bars carry a padlock, not only a colour."""
from __future__ import annotations

import numpy as np

import test_app_support  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtGui import QColor, QImage, QPainter, QTransform  # noqa: E402

from app.models.project import BarState  # noqa: E402
from app.views.timeline_view import STRIP_BOTTOM, STRIP_TOP, _BarsItem  # noqa: E402

PX_PER_S, PX_PER_UNIT = 40.0, 60.0
MARGIN = 30.0  # pixels above the strip


def _render(qtbot, states):
    """Paint the bar strip of two 2-second bars into an image; returns it as (H, W, 4) uint8."""
    bar_beats = np.array([[0.0, 0.5, 1.0, 1.5, 2.0], [2.0, 2.5, 3.0, 3.5, 4.0]])
    item = _BarsItem()
    item.set_bars(bar_beats, states, None)
    img = QImage(int(4 * PX_PER_S), int(2 * PX_PER_UNIT), QImage.Format_ARGB32)
    img.fill(QColor(0, 0, 0, 0))
    p = QPainter(img)
    # data (seconds, strip units; y up) -> pixels, as the plot's view box does
    p.setTransform(QTransform(PX_PER_S, 0, 0, -PX_PER_UNIT, 0, STRIP_TOP * PX_PER_UNIT + MARGIN))
    item.paint(p)
    p.end()
    ptr = img.constBits()
    return np.frombuffer(ptr, dtype=np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)[:, : img.width()].copy()


def _dark_pixels_in_right_end(arr, bar):
    """Count near-black pixels in the last 14 px of a bar's strip (where the padlock goes)."""
    x1 = int((bar + 1) * 2.0 * PX_PER_S)
    y_top = int(MARGIN)
    y_bot = int(MARGIN + (STRIP_TOP - STRIP_BOTTOM) * PX_PER_UNIT)
    region = arr[y_top:y_bot, x1 - 14 : x1 - 2, :3].astype(int)
    return int(np.sum(region.sum(axis=-1) < 150))


def test_locked_bar_shows_a_padlock_and_an_unlocked_one_does_not(qtbot):
    locked = BarState(segment=7, locked=True, origin="user")
    generated = BarState(segment=8, locked=False, origin="generated")
    arr = _render(qtbot, [locked, generated])
    assert _dark_pixels_in_right_end(arr, 0) > 10
    assert _dark_pixels_in_right_end(arr, 1) == 0
    arr_unlocked = _render(qtbot, [generated, generated])
    assert _dark_pixels_in_right_end(arr_unlocked, 0) == 0
