"""The Library panel and Fix tempo… (issue 15, item 2): the takes with BPM and
confidence; a take cut again on a dragged grid, one undoable command through the
document controller, ids of unchanged segments kept, the dance following."""
from __future__ import annotations

import numpy as np
import pytest

from test_app_support import close_window, demo_song, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from app.commands import fix_tempo_command  # noqa: E402
from app.models.project import BarState, ProjectModel  # noqa: E402
from app.views.library_panel import LibraryPanel, take_grid  # noqa: E402
from engine.dance import compose  # noqa: E402
from engine.library.store import Library  # noqa: E402
from test_motion_beats import periodic_motion  # noqa: E402


def _library(path):
    lib = Library.open(path)
    lib.add_take(periodic_motion(100.0, seconds=14.0, seed=1), "takes/slow.bvh")
    lib.add_take(periodic_motion(130.0, seconds=10.0, seed=2), "takes/fast.bvh")
    return lib


@pytest.fixture
def model(qtbot, home, tmp_path):  # noqa: F811
    m = ProjectModel()
    lib = _library(tmp_path / "lib.sqlite")
    m.set_library(lib, lib.path)
    m.set_song(demo_song())
    yield m
    lib.close()


def _cut(lib, take_id):
    return sorted((s.mirrored, s.start_frame, s.end_frame, s.id) for s in lib.segments if s.take_id == take_id)


def test_the_panel_lists_the_takes_with_bpm_and_confidence(qtbot, model):
    panel = LibraryPanel(model, lambda *a: None)
    qtbot.addWidget(panel)
    t = panel.table
    assert t.rowCount() == 2
    for r, take in enumerate(model.library.takes):
        assert t.item(r, 0).text() == take.path.split("/")[-1][:-4]
        assert t.item(r, 0).data(Qt.UserRole) == take.id
        assert float(t.item(r, 1).text().rstrip(" ?")) == pytest.approx(take.bpm, abs=0.05)
        assert float(t.item(r, 2).text()) == pytest.approx(take.tempo_confidence, abs=0.005)
        assert int(t.item(r, 3).text()) == take.n_segments
    assert float(t.item(0, 1).text().rstrip(" ?")) == pytest.approx(100.0, rel=0.02)


def test_fix_tempo_cuts_the_take_again_and_undo_puts_it_back(qtbot, model):
    stack = QUndoStack()
    panel = LibraryPanel(model, lambda tid, bpm, first: stack.push(fix_tempo_command(model, tid, bpm, first)))
    qtbot.addWidget(panel)
    lib = model.library
    slow, fast = lib.takes
    model.set_dance(compose.generate(lib, model.song))
    old_dance, before, others = model.dance, _cut(lib, slow.id), _cut(lib, fast.id)
    panel.table.selectRow(0)
    dlg = panel.open_fix_tempo(panel.selected_take())
    bpm, first = dlg.values()
    assert (bpm, first) == pytest.approx(take_grid(lib, slow.id), abs=1e-3)
    # Drag the 9th grid line to where 50 BPM puts it: the tempo follows (half the estimate).
    dlg.line_moved(8, first + 8 * 1.2)
    assert dlg.values() == pytest.approx((50.0, first))
    assert dlg.lines[8].value() == pytest.approx(first + 8 * 1.2)
    dlg.accept()
    assert stack.count() == 1 and "50.0 BPM" in stack.command(0).text()
    after = _cut(lib, slow.id)
    assert lib.take(slow.id).bpm == 50.0 and len(after) < len(before)
    assert _cut(lib, fast.id) == others
    assert float(panel.table.item(0, 1).text()) == 50.0  # the list follows
    stack.undo()
    assert _cut(lib, slow.id) == before and lib.take(slow.id).bpm == slow.bpm
    assert model.dance is old_dance
    stack.redo()
    assert _cut(lib, slow.id) == after


def test_unchanged_segments_keep_their_ids_and_the_bars_and_dance_follow(qtbot, model):
    stack = QUndoStack()
    lib = model.library
    slow = lib.takes[0]
    stack.push(fix_tempo_command(model, slow.id, 100.0, 1.0))
    ids = {(m, a, b): i for m, a, b, i in _cut(lib, slow.id)}
    panel = LibraryPanel(model, lambda tid, bpm, first: stack.push(fix_tempo_command(model, tid, bpm, first)))
    qtbot.addWidget(panel)
    # The grid one bar later: the first segment goes, every other keeps its frames and id.
    dlg = panel.open_fix_tempo(slow.id)
    dlg.line_moved(0, 1.0 + 4 * 0.6)
    assert dlg.values() == pytest.approx((100.0, 3.4))
    dlg.accept()
    later = {(m, a, b): i for m, a, b, i in _cut(lib, slow.id)}
    assert set(later) < set(ids) and len(later) == len(ids) - 2
    assert all(later[k] == ids[k] for k in later)
    # A bar showing a segment that the next fix removes shows the new segment that
    # covers most of its frames; a bar on the other take is untouched; the dance follows.
    segs = sorted((s.start_frame, s.id) for s in lib.segments if s.take_id == slow.id and not s.mirrored)
    (s0, first_id), (_, second_id) = segs[0], segs[1]
    other = next(s.id for s in lib.segments if s.take_id != slow.id)
    locked = {0: first_id, 1: second_id, 2: other}
    model.set_bar_states({b: BarState(segment=i, locked=True, origin="user") for b, i in locked.items()})
    model.set_dance(compose.generate(lib, model.song, locked))
    bars, dance = model.bars(), model.dance
    dlg = panel.open_fix_tempo(slow.id)
    dlg.line_moved(0, 3.4 + 0.6)  # one beat later: every segment of the take is new
    dlg.accept()
    new = {s.id: s for s in lib.segments if s.take_id == slow.id and not s.mirrored}
    assert first_id not in new and second_id not in new
    b0 = new[model.bar(0).segment]
    assert b0.start_frame == s0 + round(0.6 * slow.fps) and model.bar(0).locked  # 3 of its 4 beats
    assert model.bar(2) == bars[2]
    assert model.dance is not dance and [int(s) for s in model.dance.assignments[:3]] == [
        model.bar(b).segment for b in range(3)]
    stack.undo()
    assert model.bars() == bars and model.dance is dance


def test_view_library_shows_the_panel_and_fix_tempo_is_undoable_in_the_window(qtbot, home, tmp_path):  # noqa: F811
    from app.views.main_window import MainWindow

    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.resize(1400, 850)
    win.show()
    try:
        lib = _library(tmp_path / "own.sqlite")
        win.model.set_library(lib, lib.path)
        action = win.library_dock.toggleViewAction()
        assert action in win.view_menu.actions() and not win.library_dock.isVisible()
        action.trigger()
        assert win.library_dock.isVisible()
        panel = win.library_dock.widget()
        assert panel.table.rowCount() == 2
        before = _cut(lib, lib.takes[1].id)
        dlg = panel.open_fix_tempo(lib.takes[1].id)
        qtbot.waitExposed(dlg)
        dlg.grab().save(str(tmp_path / "fix_tempo.png"))
        win.grab().save(str(tmp_path / "window.png"))
        dlg.set_grid(65.0, 0.4)
        dlg.accept()
        assert win.undo_stack.count() == 1 and lib.take(lib.takes[1].id).bpm == 65.0
        assert _cut(lib, lib.takes[1].id) != before
        win.undo_stack.undo()
        assert _cut(lib, lib.takes[1].id) == before
    finally:
        close_window(win)
        lib.close()


def test_a_search_naming_cut_away_moves_is_set_aside_and_an_undo_brings_it_back(qtbot, model):
    """After Fix tempo… re-cuts a take, a bar whose search showed its removed
    moves shows a first page of moves that exist, Search and marks work from
    there, and undoing the re-cut brings that bar's search back."""
    stack = QUndoStack()
    lib = model.library
    model.set_session(0, model.searches.search_job(0)[1]())
    stored = model.sessions()[0]
    shown = stored.to_json()["session"]["shown"]
    take_of = {s.id: s.take_id for s in lib.segments}
    take = lib.take(take_of[shown[0]])
    bpm, first = take_grid(lib, take.id)
    stack.push(fix_tempo_command(model, take.id, bpm, first + 60.0 / bpm))  # one beat later: all new
    present = {int(i) for i in lib.ids}
    assert not set(shown) <= present
    assert model.session_entry(0) is None and set(model.searches.page(0)) <= present
    assert model.sessions()[0] is stored  # kept for the undo
    assert set(model.searches.search_job(0)[1]().page) <= present
    before, marked = model.searches.entry_with_mark(0, model.searches.page(0)[0], True)
    assert before is stored and marked.marks == [model.searches.page(0)[0]]
    stack.undo()
    assert model.session_entry(0) is stored and model.searches.page(0) == stored.page
