"""Something different in the editor (issue 25 item 3): the candidate panel's
button and the Play menu's action (Ctrl+D) give a page far from all shown for
the bar, keep the marks, undo and redo exactly, and speak Japanese."""
from __future__ import annotations

from test_app_support import demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_app_search_marks import demo_window  # noqa: F401
from test_app_workflow import open_demo, window  # noqa: F401

from PySide6.QtCore import Qt  # noqa: E402



def test_something_different_keeps_the_marks_shows_unseen_moves_and_undoes(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    m.set_selection(4)
    assert win.wait_idle(60)
    cells = win.panel.cells
    assert win.panel.different_button.isEnabled() and win.act_different.isEnabled()
    assert win.act_different.shortcut().toString() == "Ctrl+D"
    qtbot.mouseClick(cells[0].good, Qt.LeftButton)
    marked = cells[0].seg_id
    shown = list(m.session_entry(4).page)
    before = m.session_entry(4).to_json()
    qtbot.mouseClick(win.panel.different_button, Qt.LeftButton)
    assert win.wait_idle(60)
    entry = m.session_entry(4)
    assert entry.good == [marked] and entry.k == 1  # the mark is given and stays
    assert not set(entry.page) & set(shown)
    assert [c.seg_id for c in cells[:len(entry.page)]] == entry.page
    assert win.undo_stack.undoText().endswith("Something different in bar 5")
    after = entry.to_json()
    win.undo_stack.undo()
    assert m.session_entry(4).to_json() == before
    win.undo_stack.redo()
    assert m.session_entry(4).to_json() == after
    win.act_different.trigger()  # the menu's action, the same press
    assert win.wait_idle(60)
    assert m.session_entry(4).k == 2 and m.session_entry(4).good == [marked]


def test_something_different_speaks_japanese(qtbot, demo_window):
    win = demo_window
    win.set_language("ja")
    try:
        assert win.panel.different_button.text() == "違う動き"
        assert win.act_different.text() == "違う動き(&D)"
    finally:
        win.set_language("en")
    assert win.panel.different_button.text() == "Something different"
