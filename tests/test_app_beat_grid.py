"""The beat grid beat by beat in the editor: each edit an undoable command, saved in the project,
bars and dance following (app.commands.beat_grid, app.views.beat_grid_editor), on the built-in demo."""
from __future__ import annotations

import numpy as np
import pytest

from test_app_support import demo_song, make_home, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import QPointF, Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from engine import project as project_file  # noqa: E402
from app.commands import GenerateCommand, LockCommand, SetSegmentCommand  # noqa: E402
from app.models.project import BarState, ProjectModel  # noqa: E402
from app.views.beat_grid_editor import BeatGridEditor  # noqa: E402
from test_app_editor import model  # noqa: E402,F401  (the demo project fixture)


def _editor(model, stack, position=0.0):
    return BeatGridEditor(model, stack.push, None, lambda: position)


def _round_trip(stack, model, snaps):
    for i in range(len(snaps) - 1, 0, -1):
        assert model.snapshot() == snaps[i]
        stack.undo()
        assert model.snapshot() == snaps[i - 1]
    for i in range(1, len(snaps)):
        stack.redo()
        assert model.snapshot() == snaps[i]


def test_every_grid_edit_is_one_undoable_command(model):
    stack = QUndoStack()
    ed = _editor(model, stack)
    b0 = np.asarray(model.song.beats).copy()
    snaps = [model.snapshot()]

    def step(ok):
        assert ok
        snaps.append(model.snapshot())

    step(ed.move_beat(9, float(b0[9] + 0.08)))
    assert model.song.beats[9] == pytest.approx(b0[9] + 0.08)
    step(ed.insert_beat(float(0.5 * (b0[20] + b0[21]))))
    assert len(model.song.beats) == len(b0) + 1
    step(ed.delete_beat(21))  # the inserted one again
    np.testing.assert_allclose(np.delete(model.song.beats, 9), np.delete(b0, 9))
    step(ed.tempo_from_bar(8, 100.0))
    np.testing.assert_allclose(np.diff(model.song.bar_beats[9]), 0.6, atol=1e-6)
    step(ed.scale(2.0))
    step(ed.scale(0.5))
    assert stack.count() == 6
    assert [stack.command(i).text() for i in range(2)] == ["Move beat 10", f"Insert beat at {0.5 * (b0[20] + b0[21]):.2f} s"]
    assert len(model.grid["edits"]) == 6
    _round_trip(stack, model, snaps)


def test_an_edit_that_does_not_fit_changes_nothing(model):
    stack = QUndoStack()
    ed = _editor(model, stack)
    before = model.snapshot()
    b = model.song.beats
    errors = []
    ed.editFailed.connect(errors.append)
    assert not ed.move_beat(5, float(b[7]))  # past its neighbour
    assert stack.count() == 0 and model.snapshot() == before and errors


def test_tap_tempo_in_the_editor(model):
    stack = QUndoStack()
    ed = _editor(model, stack)
    true_bpm = 131.0
    taps = 5.0 + 60.0 / true_bpm * np.arange(9) + np.random.default_rng(1).uniform(-0.012, 0.012, 9)
    for i, t in enumerate(taps[:7]):
        assert ed.tap(float(t)) == i + 1
    assert not ed.finish_taps()  # 7 taps are not enough
    for t in taps:
        ed.tap(float(t))
    assert ed.finish_taps()
    assert model.song.tempo == pytest.approx(true_bpm, rel=0.01)
    after = model.song.beats[model.song.beats >= taps[0] - 0.01]
    expect = taps[0] + 60.0 / true_bpm * np.arange(len(after))
    assert np.max(np.abs(after[:20] - expect[:20])) < 0.02
    stack.undo()
    assert model.grid.get("edits") in (None, [])


def test_locked_bars_keep_their_moves_and_the_dance_follows(model):
    from engine.dance import compose

    stack = QUndoStack()
    seg = int(model.library.ids[5])
    stack.push(SetSegmentCommand(model, 3, seg))
    stack.push(LockCommand(model, [3], True))
    dance = compose.generate(model.library, model.song, model.locked_assignments(), fps=30)
    stack.push(GenerateCommand(model, dance))
    ed = _editor(model, stack)
    b = model.song.beats
    i = int(np.argmin(np.abs(b - model.song.bar_beats[3][2])))  # bar 3's third beat
    assert ed.move_beat(i, float(b[i] + 0.07))
    assert model.bar(3) == BarState(seg, True, "user")
    assert model.dance is not None and model.dance is not dance  # re-rendered at once on the new beats
    assert list(model.dance.assignments) == list(dance.assignments)
    frames = np.ceil(model.song.bar_beats[:, 0] * 30 - 1e-6).astype(int)
    np.testing.assert_array_equal(model.dance.bar_start_frames, frames)
    stack.undo()
    assert model.dance is dance


def test_grid_edits_are_saved_in_the_project(model, tmp_path):
    stack = QUndoStack()
    ed = _editor(model, stack)
    assert ed.move_beat(6, float(model.song.beats[6] - 0.05))
    assert ed.tempo_from_bar(4, 95.0)
    path = tmp_path / "p.furitsuke"
    project_file.write_json_atomic(path, model.to_json(path))
    d = project_file.read_project(path)
    assert [e["op"] for e in d["grid"]["edits"]] == ["move", "tempo"]
    other = ProjectModel()
    other.apply_loaded(d, path, demo_song(), model.library, model.library_path)
    assert other.snapshot() == model.snapshot()
    np.testing.assert_allclose(other.song.beats, model.song.beats)
    # A damaged edit list is refused with the file named.
    import json

    raw = json.loads(path.read_text())
    raw["grid"]["edits"] = [{"op": "warp"}]
    path.write_text(json.dumps(raw))
    with pytest.raises(Exception) as err:
        project_file.read_project(path)
    assert "p.furitsuke" in str(err.value)


def _drag(qtbot, view, x0: float, x1: float, y: float = 0.0) -> None:
    """A left-button drag with the mouse on a pyqtgraph plot, from data x0 to x1 at height y
    (mouse events as the window system sends them: QTest's moves carry no button; and
    paced, as pyqtgraph drops moves closer than its ``mouseRateLimit``)."""
    from PySide6.QtCore import QEvent
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    vb = view.getViewBox()
    a = QPointF(view.mapFromScene(vb.mapViewToScene(QPointF(x0, y))))
    b = QPointF(view.mapFromScene(vb.mapViewToScene(QPointF(x1, y))))
    port = view.viewport()

    def send(kind, pos, button, buttons):
        ev = QMouseEvent(kind, pos, QPointF(port.mapToGlobal(pos.toPoint())), button, buttons, Qt.NoModifier)
        QApplication.sendEvent(port, ev)

    send(QEvent.MouseMove, a, Qt.NoButton, Qt.NoButton)  # hover first, as a hand would
    qtbot.wait(15)
    send(QEvent.MouseButtonPress, a, Qt.LeftButton, Qt.LeftButton)
    for k in range(1, 9):
        qtbot.wait(15)
        send(QEvent.MouseMove, a + (b - a) * (k / 8), Qt.NoButton, Qt.LeftButton)
    send(QEvent.MouseButtonRelease, b, Qt.LeftButton, Qt.NoButton)


def test_beat_lines_on_the_timeline_drag_a_beat(qtbot, model):
    from app.views.timeline_view import TimelineView

    stack = QUndoStack()
    tl = TimelineView(model)
    qtbot.addWidget(tl)
    tl.resize(1200, 300)
    tl.show()
    qtbot.waitExposed(tl)
    tl.plot.getViewBox().setXRange(2.0, 10.0, padding=0)
    ed = BeatGridEditor(model, stack.push, tl, lambda: 0.0)
    b = model.song.beats.copy()
    visible = np.nonzero((b >= 2.0) & (b <= 10.0))[0]
    assert list(ed.lines.index) == list(visible)
    np.testing.assert_array_equal(ed.lines.times, b[visible])
    i = int(visible[2])
    gap = float(b[i + 1] - b[i])
    # a press between two beats is not a beat's: it scrolls the view, the grid stays
    _drag(qtbot, tl.plot, float(b[i]) + 0.5 * gap, float(b[i]) + 0.5 * gap + 0.15, y=0.5)
    assert stack.count() == 0
    # on the line: the beat follows the mouse, as one undoable edit
    (x0, x1), _ = tl.plot.getViewBox().viewRange()
    assert x0 < b[i] < x1
    _drag(qtbot, tl.plot, float(b[i]), float(b[i]) + 0.15, y=0.5)  # 22 px: more than a click
    assert stack.count() == 1
    assert model.song.beats[i] == pytest.approx(b[i] + 0.15, abs=0.01)  # within a pixel or two
    qtbot.waitUntil(lambda: ed.lines.times[list(ed.lines.index).index(i)] == model.song.beats[i])  # redrawn
    stack.undo()
    assert model.song.beats[i] == pytest.approx(b[i])
    # the whole song in 300 px: beats 2 px apart would be a grey comb, none of them graspable
    tl.resize(300, 300)
    tl.fit_song()
    qtbot.waitUntil(lambda: len(ed.lines.index) == 0)
    tl.resize(1200, 300)
    tl.plot.getViewBox().setXRange(2.0, 10.0, padding=0)
    qtbot.waitUntil(lambda: len(ed.lines.index) == len(visible))


def _tapped(model, bpm, first=None, count=9):
    """Taps at ``bpm`` from ``first`` s (default the first downbeat)."""
    first = float(model.song.bar_beats[0, 0]) if first is None else first
    return first + 60.0 / bpm * np.arange(count)


@pytest.mark.parametrize("factor", [1.08, 0.93])  # more bars, fewer bars
def test_a_grid_with_another_bar_count_keeps_the_dance_refitted(model, factor):
    """Issue 27 item 3: tap tempo took 32 bars to 30 and the dance was dropped while every
    bar stayed "generated". Now the dance is re-fitted: the bars that still exist keep their
    moves, bars the grid added are filled (and "generated"), and the bars, the dance and
    Export agree; undo restores everything exactly."""
    from engine.dance import compose

    stack = QUndoStack()
    dance = compose.generate(model.library, model.song, {}, fps=30)
    stack.push(GenerateCommand(model, dance))
    n0 = model.n_bars
    before = model.snapshot()
    ed = _editor(model, stack)
    for t in _tapped(model, float(model.song.tempo) * factor):
        ed.tap(float(t))
    assert ed.finish_taps()
    n1 = model.n_bars
    assert n1 != n0 and (n1 > n0) == (factor > 1)
    d = model.dance
    assert d is not None and len(d.assignments) == n1
    assert d.motion.n_frames == round(model.song.duration * d.fps)
    kept = min(n0, n1)
    assert list(d.assignments[:kept]) == list(dance.assignments[:kept])
    for b in range(n1):  # every "generated" bar holds the move the dance dances there
        st = model.bar(b)
        assert st.origin == "generated" and st.segment == int(d.assignments[b]), b
    frames = np.ceil(model.song.bar_beats[:, 0] * 30 - 1e-6).astype(int)
    np.testing.assert_array_equal(d.bar_start_frames, frames)
    after = model.snapshot()
    stack.undo()
    assert model.snapshot() == before and model.dance is dance
    stack.redo()
    assert model.snapshot() == after


def test_when_the_dance_cannot_follow_a_grid_no_bar_stays_generated(model, monkeypatch):
    """Should the dance not fit the new grid (``dance_on`` gives None: the library cannot fill
    the new bars), the bars only it had given are emptied with it; set bars stay; undo
    brings both back."""
    from engine.dance import compose

    stack = QUndoStack()
    seg = int(model.library.ids[5])
    stack.push(SetSegmentCommand(model, 2, seg))
    stack.push(GenerateCommand(model, compose.generate(model.library, model.song, model.locked_assignments(), fps=30)))
    before = model.snapshot()
    monkeypatch.setattr(model, "dance_on", lambda song, assignments=None, dancer=None: None)
    assert _editor(model, stack).scale(2.0)
    assert model.dance is None
    assert [b.origin for b in model.bars()].count("generated") == 0
    assert model.bar(2) == BarState(seg, True, "user")
    stack.undo()
    assert model.snapshot() == before
