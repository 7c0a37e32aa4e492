"""Marks by body part in the editor (issue 25 item 4): the toggle on a candidate
card, undoable, saved with the project and reopened, given at the next Search."""
from __future__ import annotations

import json

import pytest

from test_app_support import demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_app_editor import model  # noqa: F401  (the fixture: the demo's library and song)
from test_app_workflow import open_demo, window  # noqa: F401

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from app.commands import mark_good_command, mark_part_command, search_command  # noqa: E402
from app.models.project import ProjectModel  # noqa: E402
from engine import project as project_file  # noqa: E402


@pytest.fixture
def demo_window(window):  # the workflow tests' window, on the demo
    open_demo(window)
    return window


def test_the_part_toggle_is_undoable_saved_reopened_and_given_at_search(qtbot, demo_window, tmp_path):
    from app.views.main_window import MainWindow

    win, m = demo_window, demo_window.model
    bar = 4
    m.set_selection(bar)
    assert win.wait_idle(60)
    cell = win.panel.cells[0]
    seg = cell.seg_id
    assert cell.part.isEnabled() and cell.part.text() == "Whole" and m.searches.part(bar, seg) == "whole"
    before = m.snapshot()
    qtbot.mouseClick(cell.part, Qt.LeftButton)
    assert m.searches.part(bar, seg) == "upper" and cell.part.text() == "Upper"
    assert win.undo_stack.undoText() == f"Judge segment {seg} in bar {bar + 1} on the arms and upper body"
    qtbot.mouseClick(cell.good, Qt.LeftButton)
    qtbot.mouseClick(cell.part, Qt.LeftButton)
    assert m.searches.part(bar, seg) == "lower" and cell.part.text() == "Legs"
    marked = m.snapshot()
    assert marked["dancers"][0]["sessions"][str(bar)]["parts"] == [[seg, "lower"]]
    # undo puts back exactly the state before each step, redo the one after
    win.undo_stack.undo()
    assert m.searches.part(bar, seg) == "upper" and cell.part.text() == "Upper"
    win.undo_stack.undo()
    win.undo_stack.undo()
    assert m.snapshot() == before and cell.part.text() == "Whole"
    for _ in range(3):
        win.undo_stack.redo()
    assert m.snapshot() == marked and cell.part.text() == "Legs"
    # saved with the project and read back
    path = tmp_path / "parts.furitsuke"
    assert win.save_project(path)
    win2 = MainWindow(interactive=False)
    qtbot.addWidget(win2)
    win2.document.open_project(str(path))
    assert win2.wait_idle(300)
    assert win2.model.snapshot() == marked, win2.errors
    win2.model.set_selection(bar)
    assert win2.wait_idle(60)
    assert win2.model.searches.part(bar, seg) == "lower" and win2.panel.cells[0].part.text() == "Legs"
    win2.close()
    # Search gives the mark on its part; undo brings the page and its parts back
    qtbot.mouseClick(win.panel.search_button, Qt.LeftButton)
    assert win.wait_idle(60)
    entry = m.session_entry(bar)
    assert entry.good == [seg] and entry.to_json()["session"]["parts"] == [[seg, "lower"]]
    assert all(c.part.text() == "Whole" for c in win.panel.cells if c.seg_id is not None)  # a new page
    win.undo_stack.undo()
    assert m.snapshot() == marked and cell.part.text() == "Legs"


def test_a_part_mark_press_is_the_engine_s_press_and_old_projects_read_as_whole_body(model, tmp_path, monkeypatch):
    from engine.search import session as search

    monkeypatch.setattr(search, "PREPARE_ROWS", 0)  # as on a large library: the next press is prepared
    bar = 3
    stack = QUndoStack()
    page = model.searches.page(bar)
    stack.push(mark_good_command(model, bar, page[1], True))
    key = model.searches.prepare_search_job(bar)[0]
    stack.push(mark_part_command(model, bar, page[1], "upper"))
    key2, job = model.searches.prepare_search_job(bar)
    assert key2 != key and key2[-1] == ("upper",)  # the part's columns of the page are prepared too
    job()
    start = model.searches.live(bar)
    s = start.session(model.library).copy()
    stack.push(search_command(model, bar))
    assert model.searches.page(bar) == s.search(good=[page[1]], parts={page[1]: "upper"})
    # a project written before body parts: no "parts" in the entry nor in its session
    doc = json.loads(json.dumps(model.to_json()))
    entry = doc["dancers"][0]["sessions"][str(bar)]
    entry["session"].pop("parts")
    for h in entry["session"]["history"]:
        h.pop("parts", None)
    path = tmp_path / "old.furitsuke"
    path.write_text(json.dumps(doc))
    parsed = project_file.parse_document(json.loads(path.read_text()), path)
    assert "parts" not in parsed["dancers"][0]["sessions"][str(bar)]
    m2 = ProjectModel()
    m2.apply_loaded(parsed, path, model.song, model.library, demo_paths().library_path)
    assert m2.searches.part(bar, page[1]) == "whole"
    assert m2.session_entry(bar).session(model.library).parts == {}
    bad = json.loads(json.dumps(model.to_json()))
    bad["dancers"][0]["sessions"][str(bar)]["parts"] = [[page[0], "feet"]]
    with pytest.raises(Exception, match="body part"):
        project_file.parse_document(bad, path)


def test_the_part_toggle_speaks_japanese(qtbot, demo_window):
    win = demo_window
    win.model.set_selection(2)
    assert win.wait_idle(60)
    cell = win.panel.cells[0]
    win.set_language("ja")
    try:
        assert cell.part.text() == "全身"
        qtbot.mouseClick(cell.part, Qt.LeftButton)
        assert cell.part.text() == "上半身"
        assert "上半身" in win.undo_stack.undoText()
        assert "全身" in cell.part.toolTip()
    finally:
        win.set_language("en")
    assert cell.part.text() == "Upper"
