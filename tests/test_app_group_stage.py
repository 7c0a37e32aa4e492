"""The group in the editor (issue 26, pytest-qt): View ▸ Stage docked on the play head with the
current dancer ringed; a dragged dot, a preset, a removed keyframe, travel counts and hold on
spot as one undo step each, saved and opened again; modes set on the selected bars from
Edit ▸ Group, drawn as bands on the dancers' rows with the keyframes as ticks; contacts from
the menu and from a dot's menu, drawn as a line. On the built-in demo song and moves.
"""
from __future__ import annotations

import pytest

from test_app_support import close_window, home, shown_window  # noqa: F401

from PySide6.QtCore import QPointF, Qt  # noqa: E402
from PySide6.QtGui import QColor, QUndoStack  # noqa: E402
from PySide6.QtTest import QTest  # noqa: E402

from app.commands import BeatGridCommand  # noqa: E402
from app.models import stage  # noqa: E402
from app.views import group_menu  # noqa: E402
from app.views.stage_view import CONTACT, DOT_RADIUS_PX, SNAP_M  # noqa: E402
from app.views.timeline_modes import BAND_H, KEYFRAME, MODE_COLOURS, TICK_Y  # noqa: E402
from app.views.timeline_view import row_top  # noqa: E402
from engine import project as project_file  # noqa: E402
from test_app_editor import model  # noqa: E402,F401  (the demo's library and song in a model)


@pytest.fixture
def trio(qtbot, home):  # noqa: F811
    """The demo with three dancers (the third current), the stage dock shown."""
    win = shown_window(qtbot, (1400, 900))
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready, win.errors
    win.act_add_dancer.trigger()
    win.act_add_dancer.trigger()
    toggle = win.stage_dock.toggleViewAction()
    assert toggle in win.view_menu.actions() and not win.stage_dock.isVisible()
    toggle.trigger()
    qtbot.waitUntil(win.stage_view.isVisible)
    win.undo_stack.clear()
    yield win
    close_window(win)


def _spots(view):
    return [list(s) for s in view.spots]


def _close(a, b, tol=1e-6):
    return all(abs(x - y) <= tol for p, q in zip(a, b) for x, y in zip(p, q)) and len(a) == len(b)


def test_the_stage_follows_the_play_head_and_rings_the_current_dancer(trio, qtbot):
    win = trio
    m, view, edits = win.model, win.stage_view, win.document.group
    m.set_selection(2)
    edits.preset("line")
    m.set_selection(6)
    edits.preset("circle")
    m.set_selection(None)
    line, circle = stage.preset_spots("line", 3), stage.preset_spots("circle", 3)
    win.seek(m.bar_time(3)[0])
    win.playback.positionChanged.emit(win.playback.position())
    assert _close(_spots(view), line) and view.caption == "Bar 4"
    travel = m.bar_time(5)  # into bar 7's keyframe over the bar before it
    win.playback.positionChanged.emit(sum(travel) / 2)
    mid = _spots(view)
    assert not _close(mid, line, 0.05) and not _close(mid, circle, 0.05)
    win.playback.positionChanged.emit(m.bar_time(6)[0])
    assert _close(_spots(view), circle) and view.caption == "Bar 7: formation keyframe"
    # paused with a bar selected: that bar's keyframe spots (what a drag there edits)
    m.set_selection(3)
    assert _close(_spots(view), line) and view.caption == "Bar 4"
    assert view.current == m.current_dancer == 2
    m.set_current_dancer(0)
    assert view.current == 0
    img = view.grab().toImage()
    c = view.to_pixel(*view.spots[0][:2])
    ring = QColor(img.pixel(int(c.x() + DOT_RADIUS_PX + 4), int(c.y())))
    assert ring.lightness() > 200, ring.name()  # the white ring round the current dancer


def _drag(view, dancer: int, to):
    start = view.to_pixel(*view.spots[dancer][:2]).toPoint()
    end = view.to_pixel(*to).toPoint()
    QTest.mousePress(view, Qt.LeftButton, Qt.NoModifier, start)
    QTest.mouseMove(view, end)
    QTest.mouseRelease(view, Qt.LeftButton, Qt.NoModifier, end)


def test_formation_edits_are_one_undo_step_each_and_the_file_keeps_them(trio, qtbot, tmp_path):
    win = trio
    m, view, stack = win.model, win.stage_view, win.undo_stack
    m.set_selection(4)
    assert m.group["formations"] == []
    _drag(view, 1, (1.0, -2.0))
    (kf,) = m.group["formations"]
    line = stage.preset_spots("line", 3)
    assert kf["bar"] == 4 and kf["travel_counts"] is None
    assert kf["spots"][0] == line[0] and kf["spots"][2] == line[2]
    x, z, _ = kf["spots"][1]
    assert abs(x - 1.0) <= SNAP_M / 2 and abs(z + 2.0) <= SNAP_M / 2
    assert stack.count() == 1 and stack.undoText() == "Move Dancer 2 on the stage at bar 5"
    assert _close(_spots(view), kf["spots"]) and view.caption == "Bar 5: formation keyframe"
    _drag(view, 0, (-3.0, 1.0))  # the same keyframe again: still one keyframe, one more step
    assert len(m.group["formations"]) == 1 and stack.count() == 2
    stack.undo()
    assert m.group["formations"] == [kf]
    stack.undo()
    assert m.group["formations"] == [] and _close(_spots(view), line)
    stack.redo()
    assert m.group["formations"] == [kf]
    # the presets, from Edit ▸ Group ▸ Formation and from the view's menu
    win.act_presets[3].trigger()  # circle
    assert _close(m.group["formations"][0]["spots"], stage.preset_spots("circle", 3))
    view.presetChosen.emit("rows")
    assert _close(m.group["formations"][0]["spots"], stage.preset_spots("rows", 3))
    assert stack.undoText() == "Formation Two rows at bar 5"
    # travel counts: the keyframe's, checked in the menu
    group_menu.update(win)
    assert win.act_travel[0].isChecked() and win.act_remove_keyframe.isEnabled()
    win.act_travel[3].trigger()  # 4 counts
    assert m.group["formations"][0]["travel_counts"] == 4
    group_menu.update(win)
    assert win.act_travel[3].isChecked() and not win.act_travel[0].isChecked()
    win.act_hold_on_spot.trigger()
    assert m.group["hold_on_spot"] is True and stack.undoText() == "Hold the dancers on their spots"
    saved = dict(m.group)
    path = tmp_path / "trio.furitsuke"
    assert win.save_project(path)
    assert project_file.read_project(path)["group"] == saved
    win.document.load_demo()
    assert win.wait_idle(300) and m.group["formations"] == []
    win.document.open_project(str(path))
    assert win.wait_idle(300) and m.group == saved and m.n_dancers == 3
    m.set_selection(4)
    group_menu.update(win)
    win.act_remove_keyframe.trigger()
    assert m.group["formations"] == [] and not win.act_remove_keyframe.isEnabled()
    stack.undo()
    assert m.group == saved


def _pixel(tl, img, t: float, y: float, dx: int = 0) -> QColor:
    """The timeline's pixel at time ``t`` and plot height ``y``, ``dx`` px to the right."""
    p = tl.plot.mapTo(tl, tl.plot.mapFromScene(tl.plot.getViewBox().mapViewToScene(QPointF(t, y))))
    return QColor(img.pixel(p.x() + dx, p.y()))


def test_modes_on_the_selected_bars_are_bands_on_the_rows_and_keyframes_ticks(trio, qtbot):
    win = trio
    m, tl, stack = win.model, win.timeline, win.undo_stack
    assert win.group_menu.menuAction() in win.edit_menu.actions()
    assert win.group_menu.menuAction() in win.bar_menu().actions()
    m.set_current_dancer(1)
    m.set_selection(2, 5)
    group_menu.update(win)
    assert all(a.isEnabled() for a in win.act_modes)
    win.act_modes[2].trigger()  # mirror, led by dancer 2 (index 1)
    assert stack.undoText() == "Mirror on bars 3–6"
    assert sorted(tl.modes.bands()) == [(0, 2, 5, "mirror", 1, True), (1, 2, 5, "mirror", 1, False),
                                        (2, 2, 5, "mirror", 1, True)]
    assert [t.toPlainText() for t in tl.modes.tags] == ["Mirror"]
    m.set_selection(3, 4)
    win.act_modes[0].trigger()  # each their own in the middle: the span is cut in two
    assert sorted((b[1], b[2]) for b in tl.modes.bands() if b[0] == 1) == [(2, 2), (5, 5)]
    m.set_selection(8, 9)
    win.act_modes[4].trigger()  # canon by 2 counts
    assert stack.undoText() == "Canon by 2 counts on bars 9–10"
    assert "Canon ×2" in [t.toPlainText() for t in tl.modes.tags]
    m.set_selection(6)
    win.act_presets[0].trigger()
    assert tl.modes.ticks() == [6]
    qtbot.wait(50)
    img = tl.grab().toImage()

    def inside(bar):  # a time in the bar off its beats (the beat grid's lines cross the rows there)
        t0, t1 = m.bar_time(bar)
        return t0 + 0.37 * (t1 - t0)

    assert _pixel(tl, img, inside(8), row_top(1) - BAND_H / 2) == MODE_COLOURS["canon"]
    assert _pixel(tl, img, inside(2), row_top(1) - BAND_H / 2) == MODE_COLOURS["mirror"]
    assert _pixel(tl, img, inside(3), row_top(1) - BAND_H / 2) != MODE_COLOURS["mirror"]
    assert _pixel(tl, img, m.bar_time(6)[0], TICK_Y, dx=2) == KEYFRAME  # beside the bar's line
    # the last dancer, current, removed: its bands go with it (the group was replaced with the
    # dancers already in place: a redraw on the old current index read past the list)
    m.set_current_dancer(2)
    win.act_remove_dancer.trigger()
    assert m.n_dancers == 2 and sorted({b[0] for b in tl.modes.bands()}) == [0, 1]
    while stack.canUndo():
        stack.undo()
    assert tl.modes.bands() == [] and tl.modes.ticks() == [] and tl.modes.tags == []


def test_contacts_from_the_menu_and_a_dot_s_menu_are_drawn_as_a_line(trio, qtbot):
    win = trio
    m, view, stack = win.model, win.stage_view, win.undo_stack
    group_menu.fill_contacts(win)
    pairs = [a.text() for a in win.contacts_menu.actions()]
    assert pairs == ["Dancer 1 and Dancer 2", "Dancer 1 and Dancer 3", "Dancer 2 and Dancer 3"]
    win.contacts_menu.actions()[1].trigger()
    assert m.group["contacts"] == [[0, 2]] and view.contacts == [(0, 2)]
    assert stack.undoText() == "Allow contact between Dancer 1 and Dancer 3"
    img = view.grab().toImage()
    a, b = view.to_pixel(*view.spots[0][:2]), view.to_pixel(*view.spots[2][:2])
    along = [a + (b - a) * (k / 40) for k in range(6, 15)]  # between dot 1 and the middle dot
    assert any(QColor(img.pixel(int(p.x()), int(p.y()))) == CONTACT for p in along)
    menu = view.menu_at(1)
    contact = [x for x in menu.actions() if x.isCheckable()]
    assert [x.text() for x in contact] == ["Allow contact between Dancer 2 and Dancer 1",
                                           "Allow contact between Dancer 2 and Dancer 3"]
    contact[0].trigger()
    assert m.group["contacts"] == [[0, 1], [0, 2]]
    assert view.menu_at(0).actions()[-2].isChecked()  # dancer 1's entry for dancer 2, checked now
    stack.undo()
    stack.undo()
    assert m.group["contacts"] == [] and view.contacts == []


def test_a_grid_that_leaves_fewer_bars_cuts_the_group_and_its_undo_gives_it_back(model):
    """A keyframe or a span past the new last bar made a project the file reader refuses."""
    m = model
    n = m.n_bars
    spots = [[0.0, 0.0, 0.0]]
    m.set_group({**m.group, "formations": [{"bar": 2, "spots": spots}, {"bar": n - 1, "spots": spots}],
                 "modes": []})
    before = m.group
    stack = QUndoStack()
    stack.push(BeatGridCommand(m, float(m.song.tempo) / 2.0, None))
    assert m.n_bars < n - 1
    assert [f["bar"] for f in m.group["formations"]] == [2]
    project_file.validate(m.to_json())  # the file reader takes it
    stack.undo()
    assert m.group == before


def test_mirror_of_the_chosen_dancers_and_a_click_on_a_dot_makes_its_dancer_current(trio, qtbot):
    win = trio
    m, view, stack = win.model, win.stage_view, win.undo_stack
    QTest.mouseClick(view, Qt.LeftButton, Qt.NoModifier, view.to_pixel(*view.spots[0][:2]).toPoint())
    assert m.current_dancer == 0 and view.current == 0 and stack.count() == 0  # no edit
    m.set_selection(4, 7)
    group_menu.fill_mirrored(win)
    entries = win.mirrored_menu.actions()
    assert [a.text() for a in entries] == ["Dancer 2", "Dancer 3"] and not any(a.isChecked() for a in entries)
    entries[1].trigger()  # Dancer 3 only (every other would have been Dancer 2)
    (span,) = m.group["modes"]
    assert (span["mode"], span["leader"], span["mirrored"], span["first"], span["last"]) == ("mirror", 0, [2], 4, 7)
    assert stack.undoText() == "Mirror Dancer 3 on bars 5–8"
    group_menu.fill_mirrored(win)
    assert [a.isChecked() for a in win.mirrored_menu.actions()] == [False, True]
    win.mirrored_menu.actions()[0].trigger()
    assert m.group["modes"][0]["mirrored"] == [1, 2]
    win.mirrored_menu.actions()[1].setChecked(True)  # as the menu shows it now
    win.mirrored_menu.actions()[1].trigger()  # unchecks Dancer 3
    assert m.group["modes"][0]["mirrored"] == [1] and stack.undoText() == "Do not mirror Dancer 3 on bars 5–8"


def test_a_staged_group_puts_each_dot_on_its_placed_root_facing_its_heading(model):
    """Once the group is staged (``model.staged``: the placed motions), the stage view's places at
    a time are the roots of the placed motions at that frame, facing their heading; without it,
    the keyframes' places."""
    from types import SimpleNamespace

    import numpy as np

    from engine.motion import quat
    from engine.motion.skeleton import CANONICAL, Motion

    m = model
    m.set_group({**m.group, "formations": [{"bar": 0, "spots": [[2.0, -1.0, 45.0]]}]})
    assert stage.spots_at_time(m, 3.0) == [[2.0, -1.0, 45.0]]
    fps, n = 30.0, 200
    root = np.zeros((n, 3))
    root[:, 0] = np.arange(n) * 0.01  # walking to the audience's right
    rot = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (n, CANONICAL.n_joints, 1))
    rot[:, 0] = quat.from_yaw(np.full(n, np.radians(90.0)))
    m.staged = SimpleNamespace(dancers=[SimpleNamespace(motion=Motion(CANONICAL, root, rot, fps))])
    (x, z, facing), = stage.spots_at_time(m, 2.0)
    assert x == pytest.approx(0.6) and z == 0.0 and facing == pytest.approx(90.0)
    assert stage.spots_at_time(m, 100.0)[0][0] == pytest.approx(1.99)  # past its end: its last frame


def test_a_staged_dancer_past_the_edge_is_marked_on_the_stage_and_named_in_the_caption(trio, qtbot):
    """Record 033 lets the edges go where nothing on the stage keeps two dancers apart: the stage view
    then rings that dancer red while its root stands past the edge, and the caption names it."""
    from types import SimpleNamespace

    import numpy as np

    from engine.motion.skeleton import CANONICAL, Motion

    win = trio
    m, view = win.model, win.stage_view
    fps, n = 30.0, 300
    rot = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (n, CANONICAL.n_joints, 1))
    roots = [np.zeros((n, 3)) for _ in range(3)]
    roots[0][:, 0] = -2.0
    roots[2][:, 0] = 2.0
    roots[1][:, 2] = np.linspace(0.0, 5.0, n)  # dancer 2 walks downstage, past the front edge (z 4 m)
    m.set_selection(None)
    m.staged = SimpleNamespace(dancers=[SimpleNamespace(motion=Motion(CANONICAL, r, rot, fps), name=name)
                                        for r, name in zip(roots, m.dancer_names())], actions=[], unsolved=[])
    try:
        win.playback.positionChanged.emit(1.0)  # z 1.67 m: on the stage
        assert view.past_edge == [0.0, 0.0, 0.0] and "past" not in view.caption
        win.playback.positionChanged.emit(299 / fps)  # z 5 m: 1 m past the front edge
        assert view.past_edge[1] == pytest.approx(1.0, abs=0.02) and view.past_edge[0] == view.past_edge[2] == 0.0
        assert view.caption.endswith(f"{m.dancer_names()[1]} past the stage's edge"), view.caption
    finally:
        m.staged = None  # the window's other views read a real staged group
    assert stage.past_edge([[0.0, 4.0, 0.0], [6.5, -4.5, 0.0]]) == [0.0, pytest.approx(np.hypot(0.5, 0.5))]
