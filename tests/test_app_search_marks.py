"""Issue 12 in the editor: Not like this, More like this (candidate, timeline,
viewport), the reason line, Focus, undo/redo of each, and older projects."""
from __future__ import annotations

import json

import pytest

from test_app_support import demo_paths, home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_app_editor import model  # noqa: F401  (the fixture: the demo's library and song)
from test_app_workflow import open_demo, window  # noqa: F401
from test_search import schema_1_state

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from engine import project as project_file  # noqa: E402
from app.commands import mark_good_command, search_command  # noqa: E402
from app.models.project import ProjectModel  # noqa: E402
from engine.search.session import SearchSession  # noqa: E402


def test_not_like_this_is_undoable_given_at_search_and_excludes_good(model):
    stack = QUndoStack()
    bar = 4
    page = model.searches.page(bar)
    snaps = [model.snapshot()]
    stack.push(mark_good_command(model, bar, page[0], True))
    stack.push(mark_good_command(model, bar, page[1], True, "bad"))
    assert model.searches.marks(bar) == [page[0]] and model.searches.bad_marks(bar) == [page[1]]
    stack.push(mark_good_command(model, bar, page[0], True, "bad"))  # Not like this takes the Good mark away
    assert model.searches.marks(bar) == [] and model.searches.bad_marks(bar) == [page[1], page[0]]
    snaps.append(model.snapshot())
    stack.push(search_command(model, bar))
    session = model.session_entry(bar).to_json()["session"]
    assert session["bad"] == [page[1], page[0]] and model.searches.bad_marks(bar) == []
    assert "Not like this" not in stack.command(1).text() and "not like this" in stack.command(1).text()
    # the same press, made by the engine directly on the same state, gives the same page
    s = SearchSession.from_json(snaps[0]["dancers"][0]["sessions"].get(str(bar)) or model.searches.first_entry(bar).to_json()["session"],
                                model.library)
    assert s.search(bad=[page[1], page[0]]) == model.searches.page(bar)
    for _ in range(4):
        stack.undo()
    assert model.snapshot() == snaps[0]
    for _ in range(4):
        stack.redo()
    assert model.session_entry(bar).to_json()["session"]["bad"] == [page[1], page[0]]


def test_reasons_say_why_each_candidate_is_there(model):
    bar = 2
    page = model.searches.page(bar)
    assert set(model.searches.reasons(bar)) == set(page)
    assert {k for k, _ in model.searches.reasons(bar).values()} <= {"music", "new"}
    stack = QUndoStack()
    stack.push(mark_good_command(model, bar, page[0], True))
    stack.push(search_command(model, bar))
    kinds = model.searches.reasons(bar)
    assert ("like", page[0]) in kinds.values()


def test_an_old_project_s_search_goes_on_as_the_paper_s(model, tmp_path):
    """A version-2 project (search state schema 1, no Not like this) opens, and its
    bar's next page is what the paper's Eros and focus give; new bars use the settings."""
    bar = 5
    s = SearchSession(model.library, float(model.song.bar_intensity_norm[bar]), measure="eros", focus="paper",
                      page_size=6)
    s.first_page()
    s.search(good=[s.page[0]])
    v1 = schema_1_state(s)
    doc = model.to_json()
    one = doc.pop("dancers")[0]  # written as version 2 was: one body's bars at the top level
    del doc["group"]
    doc.update(schema_version=2, bars=one["bars"], dance=one["dance"])
    doc["sessions"] = {str(bar): {"session": v1, "page": list(s.page), "marks": [s.page[1]]}}
    path = tmp_path / "old.furitsuke"
    path.write_text(json.dumps(doc))
    parsed = project_file.parse_document(json.loads(path.read_text()), path)
    assert parsed["schema_version"] == project_file.SCHEMA_VERSION and parsed["dancers"][0]["sessions"][str(bar)]["bad"] == []
    m2 = ProjectModel()
    m2.apply_loaded(parsed, path, model.song, model.library, demo_paths().library_path)
    stack = QUndoStack()
    stack.push(search_command(m2, bar))
    assert m2.searches.page(bar) == s.search(good=[s.page[1]])
    assert m2.session_entry(bar).measure == "eros"
    assert m2.searches.first_entry(bar + 1).measure == "moves"


@pytest.fixture
def demo_window(window):  # the workflow tests' window, on the demo
    open_demo(window)
    return window


def test_more_like_this_from_candidate_timeline_and_viewport_gives_one_page(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    bar = 3
    m.set_selection(bar)
    assert win.wait_idle(60)
    cell = win.panel.cells[0]
    move = cell.seg_id
    m.set_selected_candidate(move)
    win.document.set_candidate()  # bar 3 now has the candidate's move
    assert m.bar(bar).segment == move
    start = m.snapshot()
    pages = []
    for way in ("candidate", "timeline", "viewport"):
        m.set_selection(bar)
        if way == "candidate":
            qtbot.mouseClick(win.panel.cells[0].more, Qt.LeftButton)
        elif way == "timeline":
            win.act_more_like.trigger()
        else:
            m.set_selection(0)  # the viewport goes by the play head, not the selection
            s, e = m.bar_time(bar)
            win.seek((s + e) / 2)
            win.act_more_like_here.trigger()
        assert win.wait_idle(60)
        assert m.selected_bar == bar
        entry = m.session_entry(bar)
        assert move not in entry.good  # a temporary focus, not a mark
        pages.append(m.searches.page(bar))
        assert "More like" in win.undo_stack.command(win.undo_stack.index() - 1).text()
        win.undo_stack.undo()
        assert m.snapshot() == start
    assert pages[0] == pages[1] == pages[2]
    assert move not in pages[0]  # shown already, so never again; its neighbours instead


def test_more_like_this_keeps_the_good_marks_and_undo_puts_them_back(qtbot, demo_window):
    """With marks on a page, ≈ left "1 marked good" (issue 27 item 4): the marks stay now, the page's own
    join them, and undo restores them exactly."""
    win, m = demo_window, demo_window.model
    m.set_selection(5)
    assert win.wait_idle(60)
    cells = win.panel.cells
    qtbot.mouseClick(cells[0].good, Qt.LeftButton)
    win.search()
    assert win.wait_idle(60)
    marked = [cells[1].seg_id, cells[3].seg_id]
    for i in (1, 3):
        qtbot.mouseClick(cells[i].good, Qt.LeftButton)
    assert "3 marked good" in win.panel.title.text()
    before = m.session_entry(5).to_json()
    qtbot.mouseClick(cells[2].more, Qt.LeftButton)
    assert win.wait_idle(60)
    entry = m.session_entry(5)
    assert entry.good[-2:] == marked and len(entry.good) == 3 and "3 marked good" in win.panel.title.text()
    win.undo_stack.undo()
    assert m.session_entry(5).to_json() == before and "3 marked good" in win.panel.title.text()


def test_panel_not_like_this_reason_line_and_focus(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    m.set_selection(2)
    assert win.wait_idle(60)
    cells = win.panel.cells
    assert all(c.reason.text() for c in cells if c.seg_id is not None)  # "fits this bar's loudness" / "something new"
    seg = cells[1].seg_id
    qtbot.mouseClick(cells[1].bad, Qt.LeftButton)
    assert m.searches.bad_marks(2) == [seg] and cells[1].bad.isChecked()
    assert "0 marked good" in win.panel.title.text()
    qtbot.mouseClick(cells[0].good, Qt.LeftButton)
    assert "1 marked good" in win.panel.title.text()
    win.search()
    assert win.wait_idle(60)
    assert any(c.reason.text().startswith("like your ★") for c in cells if c.seg_id is not None)
    # the search took the mark in: it still counts (the new page has no marks of its own yet)
    assert "search 1  ·  1 marked good" in win.panel.title.text()
    win.undo_stack.undo()  # the search
    win.undo_stack.undo()  # the Good mark
    win.undo_stack.undo()  # Not like this
    assert m.searches.bad_marks(2) == [] and not cells[1].bad.isChecked()
    # Focus on the panel is the project's setting, undoable
    box = win.panel.focus
    box.setCurrentIndex(box.findData("paper"))
    assert m.settings["focus"] == "paper"
    assert m.searches.first_entry(7).to_json()["session"]["focus"] == "paper"
    win.undo_stack.undo()
    assert m.settings["focus"] == "quick" and box.currentData() == "quick"


def test_the_next_press_is_prepared_off_the_gui_thread_and_gives_the_same_page(qtbot, demo_window, monkeypatch):
    """While a page is shown (first page, after a Search, after its undo and
    redo) the editor prepares the bar's next press on a worker; the press uses
    what was prepared and gives the page a cold press gives. A library under
    PREPARE_ROWS (the demo's) is never prepared."""
    import threading

    from engine.search import session as search

    import numpy as np
    from types import SimpleNamespace

    win, m = demo_window, demo_window.model
    f = m.library.features
    # The cold presses are made on copies of the arrays: prepared columns are
    # kept for the arrays they were computed from, so these never touch them.
    copies = SimpleNamespace(ids=np.array(m.library.ids), features=SimpleNamespace(
        **{k: np.array(getattr(f, k)) for k in ("traj", "eig_vecs", "eig_vals", "intensity_norm", "mirror_row")}))
    slot = m.searches.pages.columns  # the one slot the editor's bars share
    slot.clear()
    m.set_selection(2)
    assert win.wait_idle(60)
    assert len(m.library) < search.PREPARE_ROWS and m.searches.prepare_search_job(2) is None
    assert slot.holding == 0
    monkeypatch.setattr(search, "PREPARE_ROWS", 0)  # as on a large library
    on_gui, used = [], []
    real_prepare, real_take = search.SearchSession.prepare_search, slot.take

    def prepare(session):
        on_gui.append(threading.current_thread() is threading.main_thread())
        return real_prepare(session)

    def take(arrays, *args):
        got = real_take(arrays, *args)
        if arrays[0] is f.traj or arrays[0] is f.eig_vecs:  # the editor's, not the cold copies'
            used.append(got is not None)
        return got

    monkeypatch.setattr(search.SearchSession, "prepare_search", prepare)
    monkeypatch.setattr(slot, "take", take)
    bar = 3
    m.set_selection(bar)
    assert win.wait_idle(60)
    page = m.searches.page(bar)
    assert len(on_gui) == 1 and slot.holding == len(m.library) * len(page) * 4
    win.document.mark(page[1], True)
    assert win.wait_idle(60)
    assert len(on_gui) == 1  # a mark changes no column: nothing prepared again
    start = m.session_entry(bar).to_json()["session"]
    cold = SearchSession.from_json(start, copies).search(good=[page[1]])
    win.act_search.trigger()
    assert win.wait_idle(60)
    assert used == [True] and m.searches.page(bar) == cold
    after = m.session_entry(bar)
    assert len(on_gui) == 2 and slot.holding > 0  # the new page's next press
    cold_next = SearchSession.from_json(after.to_json()["session"], copies).search(good=[cold[0]])
    win.undo_stack.undo()  # the mark's page again, prepared again
    assert win.wait_idle(60)
    assert m.searches.page(bar) == page and len(on_gui) == 3
    win.act_search.trigger()  # its press again, through what was just prepared
    assert win.wait_idle(60)
    assert used == [True, True] and m.searches.page(bar) == cold
    win.undo_stack.undo()
    win.undo_stack.redo()
    assert win.wait_idle(60)
    assert m.searches.page(bar) == cold
    win.document.mark(cold[0], True)
    win.act_search.trigger()
    assert win.wait_idle(60)
    assert used[-1] is True and m.searches.page(bar) == cold_next
    assert not any(on_gui)  # never on the GUI thread


def test_a_bar_s_previews_are_fitted_off_the_gui_thread(qtbot, demo_window, monkeypatch):
    """Selecting a bar and pressing Search: the six previews' fitting onto the bar
    and their forward kinematics run on a worker with the page, never on the GUI
    thread (on a 10,000-segment library they were most of a click), and the
    previews show what fitting on the GUI thread showed."""
    import threading

    import numpy as np

    from app.views import skeleton_view
    from engine.dance import compose

    win, m = demo_window, demo_window.model
    calls = []
    real_fit, real_fk = compose.fit_segment, skeleton_view.forward_kinematics

    def fit(*args, **kw):
        calls.append(("fit", threading.current_thread() is threading.main_thread()))
        return real_fit(*args, **kw)

    def fk(*args, **kw):
        calls.append(("fk", threading.current_thread() is threading.main_thread()))
        return real_fk(*args, **kw)

    monkeypatch.setattr(compose, "fit_segment", fit)
    monkeypatch.setattr(skeleton_view, "forward_kinematics", fk)
    for step in ("bar 3", "bar 6", "search"):
        if step == "search":
            win.document.mark(win.panel.cells[0].seg_id, True)
            win.act_search.trigger()
        else:
            m.set_selection(int(step.split()[1]))
        assert win.wait_idle(60)
        bar = m.selected_bar
        page = m.searches.page(bar)
        assert win.panel.page_ids() == page and len(page) == 6
        bb = np.asarray(m.song.bar_beats[bar], dtype=np.float64)
        for cell in win.panel.cells:
            motion, beats = m.library.segment_motion(cell.seg_id)
            want = real_fit(motion, beats, bb - bb[0], float(m.settings["fps"]))
            shown = cell.view.motion()
            assert np.array_equal(shown.root_pos, want.root_pos) and np.array_equal(shown.local_rot, want.local_rot)
            pos, _ = real_fk(want.skeleton, want.root_pos, want.local_rot)
            win.panel.timer.stop()
            cell.view.set_time(0.0)  # the first frame: no interpolation between two
            assert np.array_equal(cell.view.pose_points(), pos[0].astype(np.float32))
    assert {kind for kind, _ in calls} == {"fit"}  # fitted on the worker, and FK with it
    assert not any(gui for _, gui in calls), calls


def test_a_refresh_that_changes_nothing_restyles_no_candidate(qtbot, demo_window, monkeypatch):
    """The panel refreshes on every selection, mark and page: a cell whose state did
    not change is not styled or labelled again (a style sheet set again restyles
    the cell and its buttons, a few ms a cell on every click)."""
    win, m = demo_window, demo_window.model
    m.set_selection(2)
    assert win.wait_idle(60)
    styled, named = [], []
    for cell in win.panel.cells:
        real_style, real_parts = cell.setStyleSheet, cell.label.set_parts
        monkeypatch.setattr(cell, "setStyleSheet", lambda s, c=cell, f=real_style: (styled.append(c.index), f(s)))
        monkeypatch.setattr(cell.label, "set_parts", lambda n, t, c=cell, f=real_parts: (named.append(c.index), f(n, t)))
    labels = [c.full_label() for c in win.panel.cells]
    win.panel.refresh()
    assert styled == [] and named == []
    assert [c.full_label() for c in win.panel.cells] == labels
    m.set_selected_candidate(win.panel.cells[1].seg_id)  # one cell's frame changes
    assert styled == [1] and named == []
    assert "#ffd24a" in win.panel.cells[1].styleSheet() and "#ffd24a" not in win.panel.cells[0].styleSheet()
    m.set_selected_candidate(None)
    assert styled == [1, 1] and "#ffd24a" not in win.panel.cells[1].styleSheet()


def test_a_library_s_search_kernel_is_warmed_before_the_first_click(qtbot, demo_window, monkeypatch):
    """A library arriving (no bar selected, nothing searched yet) has its search
    kernel warmed once the editor is left alone a moment, not at the first bar's
    first page, where its import and load stalled the click (about 1 s at
    10,000 segments)."""
    from engine.search import similarity

    win, m = demo_window, demo_window.model
    m.set_selection(None)
    assert win.wait_idle(60)
    calls = []
    monkeypatch.setattr(similarity, "warm", lambda n_rows, measure: calls.append((n_rows, measure)))
    m.set_library(m.library, m.library_path)
    assert calls == []  # not at once: the library's arrival has its own work to show
    qtbot.waitUntil(lambda: bool(calls), timeout=5000)
    assert calls == [(len(m.library), m.searches.measure_and_focus()[0])]
    assert m.selected_bar is None
