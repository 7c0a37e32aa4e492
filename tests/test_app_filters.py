"""Filters in the editor (issue 25 item 5): the Library panel's Search only these, a
tempo range and a mirror choice restrict the selected bar's search; the candidate
panel says a filter is on and clears it; every step undoes and redoes exactly, is
saved with the project, says why a page is empty, and speaks Japanese."""
from __future__ import annotations

import json

from test_app_support import demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_app_search_marks import demo_window  # noqa: F401
from test_app_workflow import open_demo, window  # noqa: F401

from PySide6.QtCore import QItemSelectionModel, Qt  # noqa: E402

BAR = 4


def _select_takes(panel, rows):
    panel.table.clearSelection()
    for r in rows:
        panel.table.selectionModel().select(panel.table.model().index(r, 0),
                                            QItemSelectionModel.Select | QItemSelectionModel.Rows)


def test_search_only_these_restricts_the_bar_and_undoes_exactly(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    m.set_selection(BAR)
    assert win.wait_idle(60)
    lib = m.library
    panel = win.library_dock.widget()
    box = panel.filter_box
    assert box.only_button.isEnabled() and not box.clear_button.isEnabled()
    assert not win.panel.filter_line.isVisible()
    _select_takes(panel, [0, 1])
    takes = panel.selected_takes()
    assert len(takes) == 2
    box.mirror.setCurrentIndex(1)  # originals only
    before = m.session_entry(BAR)
    before_json = None if before is None else before.to_json()
    qtbot.mouseClick(box.only_button, Qt.LeftButton)
    assert win.wait_idle(60)
    entry = m.session_entry(BAR)
    assert entry.filter.takes == frozenset(takes) and entry.filter.mirrored is False
    segs = {s.id: s for s in lib.segments}
    assert entry.page and all(segs[i].take_id in takes and not segs[i].mirrored for i in entry.page)
    assert [c.seg_id for c in win.panel.cells[:len(entry.page)]] == entry.page
    line = win.panel.filter_line
    assert not line.isHidden() and "unmirrored only" in line.label.text()
    assert box.clear_button.isEnabled()
    assert win.undo_stack.undoText().endswith(f"Filter the search of bar {BAR + 1}")
    after_json = entry.to_json()
    assert after_json["session"]["filter"] == {"takes": sorted(takes), "mirrored": False}
    saved = json.loads(json.dumps(m.to_json()))  # what a project file keeps
    assert saved["dancers"][0]["sessions"][str(BAR)]["session"]["filter"] == {"takes": sorted(takes), "mirrored": False}
    win.undo_stack.undo()
    now = m.session_entry(BAR)
    assert (None if now is None else now.to_json()) == before_json and line.isHidden()
    win.undo_stack.redo()
    assert m.session_entry(BAR).to_json() == after_json and not line.isHidden()
    qtbot.mouseClick(win.panel.search_button, Qt.LeftButton)  # a Search keeps the filter
    assert win.wait_idle(60)
    entry = m.session_entry(BAR)
    assert entry.filter.takes == frozenset(takes)
    assert all(segs[i].take_id in takes and not segs[i].mirrored for i in entry.page)
    qtbot.mouseClick(line.clear_button, Qt.LeftButton)
    assert win.wait_idle(60)
    assert not m.session_entry(BAR).filter.restricts and line.isHidden()
    assert win.undo_stack.undoText().endswith(f"Clear the filter of bar {BAR + 1}")
    win.undo_stack.undo()
    assert m.session_entry(BAR).filter.takes == frozenset(takes)


def test_a_filter_nothing_matches_says_so(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    m.set_selection(BAR)
    assert win.wait_idle(60)
    box = win.library_dock.widget().filter_box
    win.library_dock.widget().table.clearSelection()
    slowest = min(t.bpm for t in m.library.takes)
    box.tempo.setChecked(True)
    box.bpm_min.setValue(max(box.bpm_min.minimum(), slowest / 2 - 10))
    box.bpm_max.setValue(slowest / 2 - 5)
    qtbot.mouseClick(box.only_button, Qt.LeftButton)
    assert win.wait_idle(60)
    entry = m.session_entry(BAR)
    assert entry.page == [] and entry.filter.bpm_max == box.bpm_max.value()
    assert "no move matches the filter" in win.panel.title.text()
    assert "(0 moves)" in win.panel.filter_line.label.text()
    assert all(c.seg_id is None for c in win.panel.cells)


def test_filters_speak_japanese(qtbot, demo_window):
    win = demo_window
    box = win.library_dock.widget().filter_box
    win.set_language("ja")
    try:
        assert box.only_button.text() == "これだけで検索"
        assert box.clear_button.text() == "フィルターを解除"
        assert box.mirror.itemText(2) == "左右反転したモーションだけ"
        assert win.panel.filter_line.clear_button.text() == "フィルターを解除"
    finally:
        win.set_language("en")
    assert box.only_button.text() == "Search only these"


def test_the_move_maps_call_restricts_the_bar_to_those_moves(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    m.set_selection(BAR)
    assert win.wait_idle(60)
    chosen = [int(i) for i in m.library.ids[::7][:9]]
    win.document.filter_to_moves(chosen)
    assert win.wait_idle(60)
    entry = m.session_entry(BAR)
    assert entry.page and set(entry.page) <= set(chosen) and entry.filter.segments == frozenset(chosen)
    assert "9 moves chosen" in win.panel.filter_line.label.text()
    win.undo_stack.undo()
    assert m.session_entry(BAR) is None or not m.session_entry(BAR).filter.restricts
