"""The Library panel and Fix tempo… (issue 15, item 2): the takes with BPM and
confidence; a take cut again on a dragged grid, one undoable command through the
document controller, ids of unchanged segments kept, the dance following."""
from __future__ import annotations

import threading

import numpy as np
import pytest

from test_app_support import close_window, demo_song, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from app.commands import fix_tempo_command  # noqa: E402
from app.models import library_jobs  # noqa: E402
from app.models.library_jobs import TakeCurves  # noqa: E402
from app.models.project import BarState, ProjectModel  # noqa: E402
from app.views.library_panel import LibraryPanel, take_grid  # noqa: E402
from app.workers import JobManager  # noqa: E402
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


@pytest.fixture
def jobs(qtbot, model):
    """The jobs the panel's curves run on; every one over before the library closes."""
    manager = JobManager()
    yield manager
    manager.cancel_all()
    assert manager.wait_idle()


def _panel(qtbot, model, jobs, fix=lambda *a: None):
    panel = LibraryPanel(model, fix, TakeCurves(model, jobs))
    qtbot.addWidget(panel)
    return panel


def _cut(lib, take_id):
    return sorted((s.mirrored, s.start_frame, s.end_frame, s.id) for s in lib.segments if s.take_id == take_id)


def test_the_panel_lists_the_takes_with_bpm_and_confidence(qtbot, model, jobs):
    panel = _panel(qtbot, model, jobs)
    t = panel.table
    assert t.rowCount() == 2
    for r, take in enumerate(model.library.takes):
        assert t.item(r, 0).text() == take.path.split("/")[-1][:-4]
        assert t.item(r, 0).data(Qt.UserRole) == take.id
        assert float(t.item(r, 1).text().rstrip(" ?")) == pytest.approx(take.bpm, abs=0.05)
        assert float(t.item(r, 2).text()) == pytest.approx(take.tempo_confidence, abs=0.005)
        assert int(t.item(r, 3).text()) == take.n_segments
    assert float(t.item(0, 1).text().rstrip(" ?")) == pytest.approx(100.0, rel=0.02)


def test_fix_tempo_cuts_the_take_again_and_undo_puts_it_back(qtbot, model, jobs):
    stack = QUndoStack()
    panel = _panel(qtbot, model, jobs, lambda tid, bpm, first: stack.push(fix_tempo_command(model, tid, bpm, first)))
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


def test_unchanged_segments_keep_their_ids_and_the_bars_and_dance_follow(qtbot, model, jobs):
    stack = QUndoStack()
    lib = model.library
    slow = lib.takes[0]
    stack.push(fix_tempo_command(model, slow.id, 100.0, 1.0))
    ids = {(m, a, b): i for m, a, b, i in _cut(lib, slow.id)}
    panel = _panel(qtbot, model, jobs, lambda tid, bpm, first: stack.push(fix_tempo_command(model, tid, bpm, first)))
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
        qtbot.waitUntil(lambda: dlg.curve is not None)  # computed on the document's jobs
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


class _HeldCurve:
    """``beat_curve`` held until ``release()``: records the thread it ran on and whether
    the dialog was already open then."""

    def __init__(self, monkeypatch, dialog_open=lambda: None):
        self.real = library_jobs.beat_curve
        self.threads: list = []
        self.open_when_called: list = []
        self.dialog_open = dialog_open
        self.released = threading.Event()
        monkeypatch.setattr(library_jobs, "beat_curve", self)

    def __call__(self, motion):
        self.threads.append(threading.current_thread())
        self.open_when_called.append(self.dialog_open())
        assert self.released.wait(30.0), "never released"
        return self.real(motion)

    def release(self):
        self.released.set()


def _curve_pixels(dlg) -> int:
    """Pixels of the curve's colour (120, 200, 255) in the dialog's plot."""
    img = dlg.plot.grab().toImage()
    img = img.convertToFormat(img.Format.Format_RGB32)  # kept: constBits() points into it
    px = np.frombuffer(img.constBits(), dtype=np.uint8).reshape(img.height(), -1, 4)[:, :img.width(), :3]  # BGR
    return int(np.count_nonzero((np.abs(px[..., 2].astype(int) - 120) < 30) & (px[..., 1] > 170) & (px[..., 0] > 220)))


def test_fix_tempo_opens_at_once_and_its_curve_comes_from_a_worker(qtbot, model, jobs, monkeypatch):
    """STYLE.md: no engine work on the GUI thread. The dialog is open (and says it is
    computing) before the curve exists; the curve is computed on a worker and drawn."""
    panel = _panel(qtbot, model, jobs)
    held = _HeldCurve(monkeypatch, lambda: panel.dialog is not None and panel.dialog.isVisible())
    take = model.library.takes[0]
    dlg = panel.open_fix_tempo(take.id)
    qtbot.waitUntil(lambda: bool(held.threads))
    assert dlg.isVisible() and dlg.curve is None and not dlg.status.isHidden()
    assert dlg.status.text() == "Computing the take's beat curve…"
    assert dlg.values() == pytest.approx(take_grid(model.library, take.id), abs=1e-3)  # the grid works meanwhile
    assert _curve_pixels(dlg) == 0
    held.release()
    qtbot.waitUntil(lambda: dlg.curve is not None)
    assert held.threads[0] is not threading.main_thread() and held.open_when_called == [True]
    t, speed = held.real(model.library.take_motion(take.id))
    drawn_t, drawn_speed = dlg.curve.getData()
    np.testing.assert_array_equal(drawn_t, t)
    np.testing.assert_array_equal(drawn_speed, speed)
    assert dlg.status.isHidden() and _curve_pixels(dlg) > 100


def test_closing_fix_tempo_before_its_curve_cancels_the_job(qtbot, model, jobs, monkeypatch):
    panel = _panel(qtbot, model, jobs)
    held = _HeldCurve(monkeypatch)
    dlg = panel.open_fix_tempo(model.library.takes[0].id)
    qtbot.waitUntil(lambda: bool(held.threads))
    dlg.reject()
    assert dlg.request.cancelled and jobs.busy
    held.release()
    assert jobs.wait_idle()
    assert dlg.request.done and dlg.request.job.result is None and dlg.curve is None  # ended as cancelled


def test_a_library_panel_gone_before_the_curve_leaves_nothing_to_call(qtbot, model, jobs, monkeypatch):
    from PySide6.QtCore import QCoreApplication, QEvent

    panel = LibraryPanel(model, lambda *a: None, TakeCurves(model, jobs))
    held = _HeldCurve(monkeypatch)
    request = panel.open_fix_tempo(model.library.takes[0].id).request
    qtbot.waitUntil(lambda: bool(held.threads))
    panel.deleteLater()
    QCoreApplication.sendPostedEvents(None, QEvent.DeferredDelete)
    assert request.cancelled
    held.release()
    assert jobs.wait_idle() and request.done  # and no call into the deleted dialog (pytest-qt fails on one)


def test_another_library_opened_closes_fix_tempo_and_cancels_its_curve(qtbot, model, jobs, monkeypatch, tmp_path):
    panel = _panel(qtbot, model, jobs)
    held = _HeldCurve(monkeypatch)
    dlg = panel.open_fix_tempo(model.library.takes[0].id)
    qtbot.waitUntil(lambda: bool(held.threads))
    other = _library(tmp_path / "other.sqlite")
    try:
        model.set_library(other, other.path)
        assert not dlg.isVisible() and dlg.request.cancelled and panel.table.rowCount() == 2
        held.release()
        assert jobs.wait_idle() and dlg.curve is None
    finally:
        other.close()


def test_a_take_that_cannot_be_read_says_so_in_the_dialog(qtbot, model, jobs, monkeypatch):
    from engine.errors import InputError

    def broken(motion):
        raise InputError("lib.sqlite", "the take's motion is damaged")

    monkeypatch.setattr(library_jobs, "beat_curve", broken)
    panel = _panel(qtbot, model, jobs)
    dlg = panel.open_fix_tempo(model.library.takes[0].id)
    assert jobs.wait_idle()
    assert dlg.status.text() == "lib.sqlite: the take's motion is damaged"
    assert not dlg.status.isHidden() and dlg.curve is None


def test_a_second_fix_tempo_drops_the_first_take_s_late_curve(qtbot, model, jobs, monkeypatch):
    """Fix tempo for take A, then for take B before A's curve came: A's dialog closes,
    its job is cancelled, and B's dialog draws B's curve, never A's."""
    panel = _panel(qtbot, model, jobs)
    held = _HeldCurve(monkeypatch)
    slow, fast = model.library.takes
    first = panel.open_fix_tempo(slow.id)
    qtbot.waitUntil(lambda: bool(held.threads))
    second = panel.open_fix_tempo(fast.id)
    assert not first.isVisible() and first.request.cancelled and second.isVisible() and panel.dialog is second
    assert second.curve is None and not second.status.isHidden()
    held.release()
    assert jobs.wait_idle()
    qtbot.waitUntil(lambda: second.curve is not None)
    t, speed = held.real(model.library.take_motion(fast.id))
    other_t, _ = held.real(model.library.take_motion(slow.id))
    assert len(t) != len(other_t)  # the two takes' curves tell apart (10 s and 14 s)
    drawn_t, drawn_speed = second.curve.getData()
    np.testing.assert_array_equal(drawn_t, t)
    np.testing.assert_array_equal(drawn_speed, speed)
    assert first.curve is None


def test_the_status_bar_s_cancel_tells_the_waiting_dialog(qtbot, model, jobs, monkeypatch):
    panel = _panel(qtbot, model, jobs)
    held = _HeldCurve(monkeypatch)
    dlg = panel.open_fix_tempo(model.library.takes[0].id)
    qtbot.waitUntil(lambda: bool(held.threads))
    jobs.cancel_all()  # what the status bar's Cancel does
    held.release()
    assert jobs.wait_idle()
    qtbot.waitUntil(lambda: dlg.status.text() != "Computing the take's beat curve…")
    assert dlg.status.text() == "Cancelled: the beat curve is not drawn; the grid still works."
    assert dlg.isVisible() and dlg.curve is None and not dlg.request.cancelled


def test_a_curve_of_a_library_no_longer_open_is_dropped(qtbot, model, jobs, monkeypatch, tmp_path):
    """TakeCurves alone (no dialog to close): another library opened while the curve
    is computed, and the curve is never handed on."""
    held = _HeldCurve(monkeypatch)
    got, errors = [], []
    request = TakeCurves(model, jobs).start(model.library.takes[0].id, lambda t, s: got.append(t), errors.append)
    qtbot.waitUntil(lambda: bool(held.threads))
    other = _library(tmp_path / "other.sqlite")
    try:
        model.set_library(other, other.path)
        held.release()
        assert jobs.wait_idle()
        qtbot.waitUntil(lambda: request.done)
        assert got == [] and errors == [] and not request.cancelled
        again = TakeCurves(model, jobs).start(other.takes[0].id, lambda t, s: got.append(t), errors.append)
        assert jobs.wait_idle()
        qtbot.waitUntil(lambda: again.done)
        assert len(got) == 1 and errors == []  # the same path with the open library: handed on
    finally:
        other.close()


def test_fix_tempo_on_a_take_cut_on_its_song_says_what_ok_does(qtbot, home, tmp_path, jobs):  # noqa: F811
    """A take imported with its song is cut on the song's bars: Fix tempo… says so, and that OK cuts
    it on the grid instead (no longer tied to the song); a take without a song gets no such line."""
    from engine.formats.bvh import write_bvh
    from engine.music.song import Song
    from test_song_take import click_song, take_on_beats

    song_path = click_song(tmp_path / "song.wav")
    take = tmp_path / "dance.bvh"
    write_bvh(take, take_on_beats(Song.load(song_path).beats, 3.217, 6.0, 20.0), scale=100.0)
    m = ProjectModel()
    lib = Library.open(tmp_path / "song_lib.sqlite")
    try:
        lib.import_paths([take], song=str(song_path))
        lib.add_take(periodic_motion(100.0, seconds=14.0, seed=1), "takes/slow.bvh")
        m.set_library(lib, lib.path)
        panel = _panel(qtbot, m, jobs)
        on_song, plain = sorted(lib.takes, key=lambda t: t.path != str(take))
        dlg = panel.open_fix_tempo(on_song.id)
        note = dlg.song_note
        assert not note.isHidden() and "song.wav" in note.text() and "3.2" in note.text(), note.text()
        assert "no longer tied to the song" in note.text()
        dlg.reject()
        dlg = panel.open_fix_tempo(plain.id)
        assert dlg.song_note.isHidden() and dlg.song_note.text() == ""
        dlg.reject()
    finally:
        jobs.cancel_all()
        jobs.wait_idle()
        lib.close()
