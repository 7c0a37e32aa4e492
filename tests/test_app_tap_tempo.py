"""Tap tempo in the window (issue 27 item 3): the taps and the tempo they give show while
tapping (on the timeline and in the status bar, in English and Japanese); afterwards the
timeline, the candidate panel's header, the viewport and Export agree about the generated
dance, which follows the new grid; Edit ▸ Beat Grid… shows the tapped tempo and says so.

Run under xvfb-run like the other editor tests. ``FURITSUKE_TAP_SHOTS=DIR`` also saves the
window while tapping and after (``taptempo_*.png``), to look at.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from test_app_support import close_window, home, shown_window  # noqa: F401  (sets QT_QPA_PLATFORM; a fresh $FURITSUKE_HOME)

from PySide6.QtCore import QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app import i18n  # noqa: E402
from app.views.dialogs import BeatGridDialog  # noqa: E402
from app.views.timeline_view import COLOR_GENERATED, bar_color  # noqa: E402

SHOTS = os.environ.get("FURITSUKE_TAP_SHOTS")


@pytest.fixture
def window(qtbot, home):
    i18n.install(QApplication.instance(), "en")
    win = shown_window(qtbot)
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready and win.model.dance is not None, win.errors
    win.model.set_selection(1)
    yield win
    close_window(win)
    i18n.install(QApplication.instance(), "en")


def _action(win, text):
    return next(a for a in win.beat_grid_editor.actions if i18n.without_mnemonic(a.text()) == text)


def _tap_at(win, times):
    """Press Tap Tempo with the play head at each of ``times`` (s), as a creator does while it plays."""
    tap = win.beat_grid_editor.actions[0]
    for t in times:
        win.seek(float(t))
        tap.trigger()


def _shot(win, name):
    if SHOTS:
        QApplication.processEvents()
        win.grab().save(os.path.join(SHOTS, f"taptempo_{name}.png"))


def _taps(win, factor, count=9):
    m = win.model
    return float(m.song.bar_beats[0, 0]) + 60.0 / (float(m.song.tempo) * factor) * np.arange(count)


def test_the_taps_and_their_tempo_show_while_tapping(qtbot, window):
    win = window
    readout = win.beat_grid_editor.readout
    assert not readout.isVisible()
    taps = _taps(win, 1.1)
    bpm = 60.0 / float(np.diff(taps)[0])
    _tap_at(win, taps[:1])
    assert readout.isVisible() and "1 of 8 taps" in readout.text() and "keep tapping" in readout.text()
    _tap_at(win, taps[1:5])
    assert readout.text() == f"Tap tempo: 5 of 8 taps · {bpm:.1f} BPM"
    assert win.statusBar().currentMessage() == readout.text()
    _shot(win, "tapping")
    _tap_at(win, taps[5:])
    assert readout.text() == f"Tap tempo: 9 taps · {bpm:.1f} BPM · pause or press Shift+T to apply"
    i18n.switch("ja")  # said again in the new language, still tapping
    assert readout.text() == f"タップテンポ：9 回 · {bpm:.1f} BPM · 手を止めるか Shift+T で適用"
    _tap_at(win, [taps[-1] + 60.0 / bpm])
    assert readout.text().startswith("タップテンポ：10 回") and win.statusBar().currentMessage() == readout.text()
    _shot(win, "tapping_ja")
    i18n.switch("en")
    _action(win, "Finish Tapping").trigger()
    assert readout.isVisible() and readout.text() == (f"Tap tempo: {bpm:.1f} BPM from 10 taps · "
                                                       f"{win.model.n_bars} bars")
    qtbot.waitUntil(lambda: not readout.isVisible(), timeout=10000)  # the result goes after a while


def test_fewer_taps_than_needed_say_so_and_change_nothing(window):
    win = window
    before = win.model.snapshot()
    _tap_at(win, _taps(win, 1.1, count=3))
    _action(win, "Finish Tapping").trigger()
    assert not win.beat_grid_editor.readout.isVisible()
    assert "you tapped 3" in win.statusBar().currentMessage()
    assert win.model.snapshot() == before and win.undo_stack.count() == 0


def _agree(win, qtbot):
    """What the timeline, the header, the viewport and Export say about the generated dance."""
    qtbot.waitUntil(lambda: win.wait_idle(1) and "finding" not in win.panel.title.text(), timeout=60000)
    m = win.model
    d = m.dance
    assert d is not None and len(d.assignments) == m.n_bars
    assert win.act_export.isEnabled() and win.viewport.label() == ""
    for b in range(m.n_bars):
        st = m.bar(b)
        assert st.origin == "generated" and st.segment == int(d.assignments[b]), b
        assert bar_color(st) == COLOR_GENERATED
    assert "(generated)" in win.panel.title.text()


def test_after_tapping_the_timeline_header_and_export_agree_and_undo_restores(qtbot, window):
    """The issue's contradiction: 32 bars became 30, the dancer went ("Press Generate…") and
    Export was disabled, while every bar stayed blue "generated"."""
    win = window
    m = win.model
    _agree(win, qtbot)
    n0, dance0, before = m.n_bars, m.dance, m.snapshot()
    _tap_at(win, _taps(win, 0.93))  # slower: fewer, longer bars
    _action(win, "Finish Tapping").trigger()
    assert m.n_bars < n0
    _agree(win, qtbot)
    assert list(m.dance.assignments) == list(dance0.assignments[:m.n_bars])  # the moves stay where their bars are
    _shot(win, "after")
    win.undo_stack.undo()
    assert m.snapshot() == before and m.dance is dance0
    _agree(win, qtbot)
    win.undo_stack.redo()
    _tap_at(win, _taps(win, 1.15) + 0.02)  # faster again: more bars than at first, the new ones filled
    _action(win, "Finish Tapping").trigger()
    assert m.n_bars > n0
    _agree(win, qtbot)


def _open_dialog(win, shot=None):
    """Edit ▸ Beat Grid… as the window opens it: its origin line and tempo, then Cancel."""
    seen = {}

    def read():
        dlg = QApplication.activeModalWidget()
        try:  # the dialog is closed whatever it shows, or the test would wait on it for ever
            if SHOTS and shot:
                dlg.grab().save(os.path.join(SHOTS, f"taptempo_{shot}.png"))
            assert isinstance(dlg, BeatGridDialog)
            seen.update(origin=dlg.origin.text(), bpm=dlg.bpm.value(), by_hand=dlg.bpm_override.isChecked())
        finally:
            dlg.reject()

    QTimer.singleShot(0, read)
    win.act_grid.trigger()
    return seen


def test_the_beat_grid_dialog_shows_the_tapped_tempo_and_says_it_came_from_taps(window):
    win = window
    m = win.model
    detected = float(m.analysed_song.tempo)
    seen = _open_dialog(win)
    assert seen["bpm"] == pytest.approx(detected, abs=0.01) and "Detected" in seen["origin"]
    assert "taps" not in seen["origin"]
    taps = _taps(win, 1.1)
    _tap_at(win, taps)
    _action(win, "Finish Tapping").trigger()
    tapped = 60.0 / float(np.diff(taps)[0])
    seen = _open_dialog(win, "dialog")
    assert not seen["by_hand"] and seen["bpm"] == pytest.approx(float(m.song.tempo), abs=0.01)
    assert seen["bpm"] == pytest.approx(tapped, abs=0.5)
    assert f"your 9 taps ({tapped:.2f} BPM) from {taps[0]:.2f} s" in seen["origin"]
    assert f"Detected: {detected:.2f} BPM" in seen["origin"]
    assert win.undo_stack.count() == 1  # Cancel changed nothing
    i18n.switch("ja")
    assert "9 回のタップ" in _open_dialog(win, "dialog_ja")["origin"]
