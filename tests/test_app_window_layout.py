"""Issue 27 item 7 (pytest-qt): a window made small and large again gets its wide
candidate cards back, with their "Good" word; the layout saved on quit is one that
is sane for the window's size, and one that is not is dropped on start; at the
smallest size the padlocks on locked bars never cover the bar numbers."""
from __future__ import annotations

import pytest

from test_app_support import close_window, home, shown_window  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402

from app import settings as app_settings  # noqa: E402
from app.views.candidate_panel import COMPACT_CELL_WIDTH  # noqa: E402
from app.views.window_layout import LAYOUT_VERSION, MIN_HEIGHT, MIN_WIDTH  # noqa: E402

SEQUENCE = ((MIN_WIDTH, MIN_HEIGHT), (1000, 700), (1400, 900))  # the order the issue found it in


def _window(qtbot, size=(1400, 900)):
    return shown_window(qtbot, size)


def _demo(qtbot, size=(1400, 900)):
    win = _window(qtbot, size)
    win.document.load_demo()
    assert win.wait_idle(300)
    qtbot.waitUntil(lambda: any(c.seg_id is not None for c in win.panel.cells), timeout=60000)
    return win


def _assert_wide_cards(win, where):
    """Every card as wide as the default layout makes it at 1400×900, its Good button
    showing the word, whole."""
    for cell in win.panel.cells:
        good = cell.good
        assert cell.width() >= COMPACT_CELL_WIDTH, f"{where}: card {cell.index} is {cell.width()} px"
        assert good.isVisible() and "Good" in good.text(), f"{where}: card {cell.index} shows {good.text()!r}"
        assert good.fontMetrics().horizontalAdvance(good.text()) < good.width(), f"{where}: {good.text()!r} is cut"
    assert win.panel_dock.width() >= 600 and win.timeline_dock.height() >= 200, \
        (where, win.panel_dock.width(), win.timeline_dock.height())


def test_the_cards_grow_back_after_a_small_window(qtbot, home):
    win = _demo(qtbot)
    _assert_wide_cards(win, "at start")
    for size in SEQUENCE:
        win.resize(*size)
        qtbot.wait(100)
    _assert_wide_cards(win, "after 800×550 → 1000×700 → 1400×900")
    close_window(win)


def test_the_layout_after_the_sequence_comes_back_wide_on_the_next_start(qtbot, home):
    win = _demo(qtbot)
    for size in SEQUENCE:
        win.resize(*size)
        qtbot.wait(100)
    close_window(win)  # saves the layout
    again = _window(qtbot)
    qtbot.wait(100)
    _assert_wide_cards(again, "the next start at 1400×900")
    close_window(again)


def test_a_saved_layout_that_is_not_sane_is_dropped_on_start(qtbot, home):
    """A layout saved by an earlier version: a 1400×900 window with the cards left
    at the width a 1000-px window gives them (stars without their word)."""
    win = _window(qtbot)
    win.resizeDocks([win.panel_dock], [460], Qt.Horizontal)
    qtbot.wait(50)
    assert win.panel.cells[0].width() < COMPACT_CELL_WIDTH  # the narrow layout is really narrow
    s = app_settings.settings()
    s.setValue("window/geometry", win.saveGeometry())
    s.setValue("window/state", win.saveState(LAYOUT_VERSION))
    s.sync()
    win.hide()  # not closed: closing would save a layout of its own
    again = _window(qtbot)
    qtbot.wait(100)
    _assert_wide_cards(again, "a narrow layout restored")
    close_window(again)
    close_window(win)


def test_a_layout_with_narrow_cards_is_not_saved(qtbot, home):
    win = _window(qtbot)
    close_window(win)  # a good layout saved
    good = app_settings.settings().value("window/state")
    win = _window(qtbot)
    win.resizeDocks([win.panel_dock], [460], Qt.Horizontal)
    qtbot.wait(50)
    close_window(win)
    assert app_settings.settings().value("window/state") == good


def _labels_and_padlocks(win, qtbot):
    tl = win.timeline
    tl.plot.viewport().repaint()  # the padlocks' rectangles are those of the last paint
    qtbot.wait(50)
    labels = [(i, t.sceneBoundingRect()) for i, t in enumerate(tl.labels) if t.isVisible()]
    return labels, tl.bars_item.padlocks()


@pytest.mark.parametrize("size", [(MIN_WIDTH, MIN_HEIGHT), (1400, 900)])
def test_padlocks_never_cover_the_bar_numbers(qtbot, home, size):
    win = _demo(qtbot, size)
    win.model.set_selection(0, win.model.n_bars - 1)
    win.document.lock(True)
    win.model.set_selection(0)
    qtbot.wait(100)
    assert all(b.locked for b in win.model.bars())
    win.timeline.fit_song()
    qtbot.wait(50)
    labels, locks = _labels_and_padlocks(win, qtbot)
    assert labels
    for lock in locks:
        for i, label in labels:
            assert not lock.intersects(label), f"at {size} a padlock {lock} covers bar number {i + 1} {label}"
    # zoomed in on a few bars there is room for both: the padlocks are drawn
    song = win.model.song
    win.timeline.plot.getViewBox().setXRange(float(song.bar_beats[0, 0]), float(song.bar_beats[4, 0]), padding=0)
    qtbot.wait(50)
    labels, locks = _labels_and_padlocks(win, qtbot)
    assert len(locks) >= 3, f"at {size}, zoomed on four bars, {len(locks)} padlocks"
    for lock in locks:
        for i, label in labels:
            assert not lock.intersects(label), f"zoomed at {size}: a padlock covers bar number {i + 1}"
    close_window(win)
