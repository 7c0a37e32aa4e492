"""The editor's dancers (issue 26, item 1; pytest-qt): the model holds 1 to 6 of them,
each edit of the list is one undo step, the timeline draws a row per dancer and a
click on a row makes that dancer the one edited, Generate fills every dancer, and
save, open and recovery keep them all. On the built-in demo song and moves.
"""
from __future__ import annotations

import json

import pytest

from test_app_support import close_window, home, shown_window  # noqa: F401

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from app.commands import (  # noqa: E402
    AddDancerCommand,
    GenerateCommand,
    MoveDancerCommand,
    RemoveDancerCommand,
    RenameDancerCommand,
    SearchCommand,
    SetSegmentCommand,
    mark_good_command,
)
from app.models.dancers import MAX_DANCERS, usable_name  # noqa: E402
from app.models.engine_jobs import generate_job  # noqa: E402
from app.models.project import ProjectModel  # noqa: E402
from app.views.timeline_view import STRIP_H, row_top  # noqa: E402
from engine import project as project_file  # noqa: E402
from engine.progress import Progress  # noqa: E402
from test_app_editor import model  # noqa: E402,F401  (the demo's library and song in a model)




def _three(m: ProjectModel, stack: QUndoStack) -> None:
    for _ in range(2):
        stack.push(AddDancerCommand(m))


def test_a_new_project_has_one_dancer_and_added_ones_get_the_next_name_and_colour(model):
    m, stack = model, QUndoStack()
    assert m.dancer_names() == ["Dancer 1"] and m.current_dancer == 0
    start = m.snapshot()
    _three(m, stack)
    assert m.dancer_names() == ["Dancer 1", "Dancer 2", "Dancer 3"] and m.current_dancer == 2
    assert len({d.colour for d in m.dancers()}) == 3
    assert all(len(d.bars) == m.n_bars for d in m.dancers())
    while m.n_dancers < MAX_DANCERS:
        stack.push(AddDancerCommand(m))
    with pytest.raises(ValueError):
        AddDancerCommand(m)
    while stack.canUndo():
        stack.undo()
    assert m.snapshot() == start and m.current_dancer == 0


def test_bar_edits_go_to_the_current_dancer_and_their_undo_to_the_same_one(model):
    m, stack = model, QUndoStack()
    _three(m, stack)
    seg = int(m.library.ids[5])
    m.set_current_dancer(1)
    stack.push(SetSegmentCommand(m, 4, seg))
    assert m.bar(4).segment == seg and m.bar(4, 0).segment is None and m.bar(4, 2).segment is None
    stack.push(mark_good_command(m, 6, m.searches.page(6)[0], True))
    assert m.sessions().keys() == {6} and not m.dancer(0).pages.all()
    m.set_current_dancer(0)  # another dancer current: undo still lands on dancer 2
    stack.undo()
    stack.undo()
    assert m.bar(4, 1).segment is None and not m.dancer(1).pages.all()
    stack.redo()
    assert m.bar(4, 1).segment == seg and m.bar(4).segment is None


def test_a_search_computed_for_one_dancer_lands_on_it_after_a_switch(model):
    m, stack = model, QUndoStack()
    _three(m, stack)
    m.set_current_dancer(2)
    before, job = m.searches.search_job(3)
    after = job()
    dancer = m.current_dancer
    m.set_current_dancer(0)  # clicked another row while the worker searched
    stack.push(SearchCommand(m, 3, before, after, dancer=dancer))
    assert m.dancer(2).pages.get(3) is after and m.dancer(0).pages.get(3) is None
    assert m.session_entry(3) is None  # the current dancer's (0) bar has no search
    m.set_current_dancer(2)
    assert m.session_entry(3) is after and m.searches.page(3) == after.page


def test_remove_rename_and_move_are_each_one_exact_undo_step(model):
    m, stack = model, QUndoStack()
    _three(m, stack)
    seg = int(m.library.ids[7])
    m.set_current_dancer(1)
    stack.push(SetSegmentCommand(m, 2, seg))
    m.group = project_file.validate({**m.to_json(), "group": {
        "formations": [{"bar": 0, "spots": [[-1, 0, 0], [0, 0, 0], [1, 0, 0]]}], "contacts": [[1, 2]]}})["group"]
    snaps = [m.snapshot()]
    steps = [lambda: RenameDancerCommand(m, 1, "Aya"), lambda: MoveDancerCommand(m, 1, 0),
             lambda: RemoveDancerCommand(m, 0)]
    for make in steps:
        stack.push(make())
        snaps.append(m.snapshot())
    assert [d["name"] for d in snaps[1]["dancers"]] == ["Dancer 1", "Aya", "Dancer 3"]
    assert [d["name"] for d in snaps[2]["dancers"]] == ["Aya", "Dancer 1", "Dancer 3"]
    assert snaps[2]["group"]["contacts"] == [[0, 2]] and snaps[2]["dancers"][0]["bars"][2]["segment"] == seg
    assert [d["name"] for d in snaps[3]["dancers"]] == ["Dancer 1", "Dancer 3"]
    assert snaps[3]["group"]["formations"][0]["spots"] == [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    assert snaps[3]["group"]["contacts"] == []
    assert m.current_dancer == 0  # the removed one was current: the one now in its place is
    for i in range(len(steps), 0, -1):
        assert m.snapshot() == snaps[i]
        stack.undo()
    assert m.snapshot() == snaps[0] and m.current_dancer == 1
    for i in range(1, len(steps) + 1):
        stack.redo()
        assert m.snapshot() == snaps[i]
    stack.push(RemoveDancerCommand(m, 0))
    assert m.n_dancers == 1
    with pytest.raises(ValueError):
        RemoveDancerCommand(m, 0)  # never the last dancer


def test_a_name_must_be_short_printable_and_not_another_dancer_s(model):
    dancers = model.dancers()
    assert usable_name("  Rin ", dancers) == "Rin"
    assert usable_name("Dancer 1", dancers, 0) == "Dancer 1"  # its own name
    assert usable_name("Dancer 1", dancers) is None
    assert usable_name("", dancers) is None and usable_name("x" * 41, dancers) is None
    assert usable_name("a\tb", dancers) is None


def test_generate_fills_every_dancer_with_its_own_moves_and_undoes_at_once(model):
    m, stack = model, QUndoStack()
    _three(m, stack)
    seg = int(m.library.ids[11])
    m.set_current_dancer(2)
    stack.push(SetSegmentCommand(m, 0, seg))  # a locked bar of dancer 3 stays
    start = m.snapshot()
    (_lib, _song, locked), job = generate_job(m)
    assert locked == [{}, {}, {0: seg}]
    group = job(Progress())  # a group: engine.group.group.generate_group's GroupDance
    dances = [x.dance for x in group.dancers]
    assert [x.name for x in group.dancers] == m.dancer_names()
    stack.push(GenerateCommand(m, dances))
    rows = [[b.segment for b in m.bars(k)] for k in range(3)]
    assert all(s is not None for r in rows for s in r)
    assert rows[2][0] == seg and m.bar(0, 2).locked
    assert [list(d.assignments) for d in dances] == rows
    # not clones: in every bar none of dancers 2 and 3 dances a move a dancer before it dances there,
    # nor that move mirrored
    def move(seg):
        s = m.library.segment(seg)
        return {seg, s.mirror_of} - {None}

    for b in range(m.n_bars):
        assert rows[1][b] not in move(rows[0][b])
        assert b == 0 or rows[2][b] not in move(rows[0][b]) | move(rows[1][b])
    assert m.dancer(1).dance is dances[1] and m.dance is dances[2]
    stack.undo()
    assert m.snapshot() == start
    # one dancer: the same dance as before groups (nothing avoided)
    from engine.dance import compose

    solo = ProjectModel()
    solo.set_library(m.library, m.library_path)
    solo.set_song(m.analysed_song)
    (_, _, solo_locked), solo_job = generate_job(solo)
    (dance,) = solo_job(Progress())
    plain = compose.generate(m.library, solo.song, {}, music_weight=float(solo.settings["music_weight"]),
                             fps=int(solo.settings["fps"]))
    assert list(dance.assignments) == list(plain.assignments) and solo_locked == [{}]


def test_the_file_keeps_every_dancer_and_opens_with_them(model, tmp_path):
    m, stack = model, QUndoStack()
    _three(m, stack)
    stack.push(RenameDancerCommand(m, 2, "Mio"))
    m.set_current_dancer(1)
    stack.push(SetSegmentCommand(m, 5, int(m.library.ids[3])))
    stack.push(mark_good_command(m, 5, m.searches.page(5)[1], True))
    doc = m.to_json(tmp_path / "g.furitsuke")
    assert doc["schema_version"] == 4 and "bars" not in doc
    path = tmp_path / "g.furitsuke"
    project_file.write_json_atomic(path, doc)
    d = project_file.read_project(path)
    assert [x["name"] for x in d["dancers"]] == ["Dancer 1", "Dancer 2", "Mio"]
    again = ProjectModel()
    again.apply_loaded(d, path, m.analysed_song, m.library, m.library_path)
    assert again.snapshot() == m.snapshot()
    assert again.current_dancer == 0 and again.searches.pages is again.dancer(0).pages


# --------------------------------------------------------------------------- the window
@pytest.fixture
def demo_window(qtbot, home):  # noqa: F811
    win = shown_window(qtbot, (1400, 900))
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready, win.errors
    yield win
    close_window(win)


def _click_row(qtbot, win, t: float, row: int, button=Qt.LeftButton):
    tl = win.timeline
    target = tl.plot.viewport()
    qtbot.mouseClick(target, button, Qt.NoModifier, target.mapFrom(tl, tl.strip_point(t, row)))


def test_the_timeline_draws_a_row_per_dancer_and_a_click_makes_it_current(demo_window, qtbot):
    win = demo_window
    m, tl = win.model, win.timeline
    assert tl.names == [] and tl.bars_item.boundingRect().top() == pytest.approx(row_top(0) - STRIP_H)
    win.act_add_dancer.trigger()
    win.act_add_dancer.trigger()
    assert m.n_dancers == 3 and m.current_dancer == 2
    assert [t.toPlainText() for t in tl.names] == m.dancer_names()
    assert [t.color.name() for t in tl.names] == [d.colour for d in m.dancers()]
    assert tl.bars_item.boundingRect().top() == pytest.approx(row_top(2) - STRIP_H)  # three rows drawn
    assert win.act_remove_dancer.isEnabled() and not win.act_dancer_down.isEnabled()
    t = float(sum(m.bar_time(3))) / 2
    _click_row(qtbot, win, t, 1)
    assert m.current_dancer == 1 and m.selected_bar == 3
    assert m.searches.pages is m.dancer(1).pages  # the candidate panel searches for that dancer
    assert tl.names[1].textItem.font().bold() and not tl.names[2].textItem.font().bold()
    assert win.act_dancer_up.isEnabled() and win.act_dancer_down.isEnabled()
    # the bar numbers sit on the current row
    assert tl.labels[0].pos().y() == pytest.approx(row_top(1) - STRIP_H / 2)
    # a right-click on a row: that dancer is current, and its menu (with the dancers' submenu) is asked for
    asked = []
    tl.menuRequested.disconnect()
    tl.menuRequested.connect(asked.append)
    _click_row(qtbot, win, t, 2, Qt.RightButton)
    assert m.current_dancer == 2 and len(asked) == 1
    _click_row(qtbot, win, t, 1)
    win.act_dancer_up.trigger()
    assert m.dancer_names() == ["Dancer 2", "Dancer 1", "Dancer 3"] and m.current_dancer == 0
    assert [t.toPlainText() for t in tl.names] == m.dancer_names()
    win.act_remove_dancer.trigger()
    assert m.dancer_names() == ["Dancer 1", "Dancer 3"] and win.undo_stack.undoText() == "Remove dancer Dancer 2"
    win.undo_stack.undo()
    win.undo_stack.undo()
    assert m.dancer_names() == ["Dancer 1", "Dancer 2", "Dancer 3"]
    # the Edit menu and the row's menu both offer the dancers
    assert win.dancers_menu.menuAction() in win.edit_menu.actions()
    assert win.dancers_menu.menuAction() in win.bar_menu().actions()
    # the demo's dance belongs to the first dancer; Generate then fills the new ones
    said = []
    win.prompter.info = said.append
    win.document.generate()
    assert win.wait_idle(120) and win.errors == []
    assert all(b.segment is not None for k in range(3) for b in m.bars(k))
    assert said[-1].startswith(f"3 dancers generated; {m.dancer(m.current_dancer).name}: Generated 34 bars"), said


def test_save_open_and_recovery_keep_all_dancers(demo_window, tmp_path):
    from app import settings as app_settings

    win = demo_window
    m = win.model
    win.document.dancers.add()
    win.document.dancers.rename(1, "Rin")
    assert not win.document.dancers.rename(0, "Rin") and "cannot be a dancer's name" in win.errors[-1]
    win.document.generate()
    assert win.wait_idle(120)
    recovered = json.loads(app_settings.recovery_path().read_text())["project"]
    assert [d["name"] for d in recovered["dancers"]] == ["Dancer 1", "Rin"]
    snap = m.snapshot()
    path = tmp_path / "two.furitsuke"
    assert win.save_project(path)
    win.document.load_demo()
    assert win.wait_idle(300) and m.n_dancers == 1
    n_errors = len(win.errors)
    win.document.open_project(str(path))
    assert win.wait_idle(300) and win.errors[n_errors:] == []
    assert m.dancer_names() == ["Dancer 1", "Rin"]
    assert m.snapshot() == snap  # the dances rebuilt from their moves, bit for bit
    assert all(m.dancer(k).dance is not None for k in range(2))


def test_each_row_is_painted_in_its_dancer_s_colour_and_the_others_dimmer(qtbot):
    """The bar strip painted for three dancers: three rows, each with its colour band,
    the current one in full colour, the others with the same hue at a lower alpha."""
    import numpy as np
    from PySide6.QtGui import QColor, QImage, QPainter, QTransform

    from app.models.project import BarState
    from app.views.timeline_view import COLOR_GENERATED, ROW_BAND, _BarsItem

    px_s, px_unit, margin = 40.0, 60.0, 10.0
    bar_beats = np.array([[0.0, 0.5, 1.0, 1.5, 2.0], [2.0, 2.5, 3.0, 3.5, 4.0]])
    generated = [BarState(segment=8, locked=False, origin="generated")] * 2
    colours = ["#e69f00", "#56b4e9", "#009e73"]
    item = _BarsItem()
    item.set_rows(bar_beats, [(generated, c) for c in colours], 1, None)
    img = QImage(int(4 * px_s), int(4 * px_unit), QImage.Format_ARGB32)
    img.fill(QColor(0, 0, 0, 0))
    p = QPainter(img)
    top = row_top(0)
    p.setTransform(QTransform(px_s, 0, 0, -px_unit, 0, top * px_unit + margin))
    item.paint(p)
    p.end()
    arr = np.frombuffer(img.constBits(), dtype=np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)

    def pixel(y_units):  # BGRA at x = 1 s
        return arr[int(round(margin + (top - y_units) * px_unit)), int(1.0 * px_s)]

    for row, colour in enumerate(colours):
        band = pixel(row_top(row) - STRIP_H + ROW_BAND / 2)
        assert tuple(band[2::-1]) == QColor(colour).getRgb()[:3], (row, band)
        body = pixel(row_top(row) - STRIP_H / 2)
        assert np.abs(body[2::-1].astype(int) - COLOR_GENERATED.getRgb()[:3]).max() <= 2  # rounding at alpha 150
        assert body[3] == (255 if row == 1 else 150)  # the current row opaque, the others dimmer


def test_six_dancers_rows_all_fit_in_the_window_s_timeline(demo_window, qtbot):
    """Found on the 6-dancer screenshot: a minimum plot height growing with the dancers
    pushed the last rows out of the timeline's dock, under the status bar."""
    from PySide6.QtCore import QPoint

    win = demo_window
    for _ in range(5):
        win.act_add_dancer.trigger()
    assert win.model.n_dancers == 6 and not win.act_add_dancer.isEnabled()
    qtbot.wait(50)
    tl = win.timeline
    (_x, (y0, _y1)) = tl.plot.getViewBox().viewRange()
    assert y0 <= row_top(5) - STRIP_H  # the view holds the last row
    bottom = tl.plot.mapTo(win, QPoint(0, tl.plot.height())).y()
    assert bottom <= win.statusBar().geometry().top(), (bottom, win.statusBar().geometry())
    last = tl.strip_point(float(sum(win.model.bar_time(2))) / 2, 5)
    assert tl.plot.geometry().contains(last)  # the sixth row's strip is on screen, and a click reaches it


def test_set_group_replaces_the_group_settings_checked_against_the_dancers(model, qtbot):
    """``ProjectModel.set_group`` (what the group commands call): the settings are checked
    against the dancers and bars (a spot too few is refused, nothing changed), and a change
    bumps the ``group`` revision and emits ``groupChanged``."""
    from engine.shape import ShapeError

    m = model
    stack = QUndoStack()
    _three(m, stack)
    before = json.loads(json.dumps(m.group))
    rev = m.revision("group")
    with pytest.raises(ShapeError):
        m.set_group({**before, "formations": [{"bar": 0, "spots": [[0, 0, 0], [1, 0, 0]]}]})
    assert m.group == before and m.revision("group") == rev
    g = {**before, "formations": [{"bar": 0, "spots": [[-1, 0, 0], [0, 0, 0], [1, 0, 0]]}]}
    with qtbot.waitSignal(m.groupChanged, timeout=1000):
        m.set_group(g)
    assert [s[:2] for s in m.group["formations"][0]["spots"]] == [[-1, 0], [0, 0], [1, 0]]
    assert m.revision("group") != rev


def test_six_dancers_rows_are_readable_at_the_default_window_size(demo_window, qtbot):
    """Six dancers in a 1400×900 window: the dock grows so that every row is at least as high as
    its dancer's name, each name sits inside its own row and inside the visible plot, the names do
    not overlap, the waveform keeps its height, the bars are painted in every row, and a click on
    the last row reaches it. Before, the rows shared a 230 px dock: 15 px rows under 25 px names."""
    from PySide6.QtCore import QRect

    from app.views.timeline_view import WAVE_MIN_PX

    win = demo_window
    before = win.timeline_dock.height()
    for _ in range(5):
        win.act_add_dancer.trigger()
    qtbot.wait(50)
    m, tl = win.model, win.timeline
    assert m.n_dancers == 6 and win.timeline_dock.height() > before
    t = float(sum(m.bar_time(5))) / 2
    visible = QRect(tl.plot.mapTo(tl, tl.plot.rect().topLeft()), tl.plot.size())
    visible.setBottom(tl._to_widget(t, -100.0).y())  # the view box's bottom (the time axis under it)
    visible.setTop(tl._to_widget(t, 100.0).y())
    assert tl.plot.mapTo(win, tl.plot.rect().bottomLeft()).y() <= win.statusBar().geometry().top()
    assert tl._to_widget(t, -1.0).y() - tl._to_widget(t, 1.0).y() >= WAVE_MIN_PX
    img = tl.grab().toImage()
    names = []
    for row, name in enumerate(tl.names):
        top, bottom = tl._to_widget(t, row_top(row)).y(), tl._to_widget(t, row_top(row) - STRIP_H).y()
        assert bottom - top >= tl.row_min_px() - 1, (row, top, bottom)
        rect = tl.plot.mapTo(tl, tl.plot.mapFromScene(name.sceneBoundingRect()).boundingRect().topLeft())
        label = QRect(rect, tl.plot.mapFromScene(name.sceneBoundingRect()).boundingRect().size())
        assert visible.contains(label), (row, label, visible)
        assert top - 1 <= label.top() and label.bottom() <= bottom + 1, (row, label, top, bottom)
        assert all(not label.intersects(other) for other in names), row
        names.append(label)
        centre = tl.strip_point(t, row)
        assert visible.contains(centre)
        assert img.pixelColor(centre).name() != tl.plot.backgroundBrush().color().name()  # a bar painted there
    _click_row(qtbot, win, t, 5)
    assert m.current_dancer == 5 and m.selected_bar == 5
    # a unison band on every row and a red mark on the last row: both on screen, in their colours
    from app.views import group_menu
    from app.views.timeline_modes import BAND_H, MODE_COLOURS

    m.set_selection(2, 5)
    group_menu.update(win)
    win.act_modes[1].trigger()
    assert sorted(b[0] for b in tl.modes.bands()) == list(range(6)) and tl.modes.bands()[0][3] == "unison"
    tl.unsolved.marks = lambda: [(5, 8, "overlap")]
    tl.unsolved.update()
    qtbot.wait(50)
    img = tl.grab().toImage()
    t0, t1 = m.bar_time(3)
    for row in range(6):
        band = tl._to_widget(t0 + 0.37 * (t1 - t0), row_top(row) - BAND_H / 2)
        assert visible.contains(band) and img.pixelColor(band) == MODE_COLOURS["unison"], row
    t0, t1 = m.bar_time(8)
    red = tl._to_widget(t0 + 0.37 * (t1 - t0), row_top(5) - STRIP_H * 0.6)
    assert visible.contains(red) and img.pixelColor(red) != img.pixelColor(tl.strip_point(t0 + 0.37 * (t1 - t0), 4))
    assert img.pixelColor(red).red() > 150 > img.pixelColor(red).green(), img.pixelColor(red).name()  # the red mark
    # back to one dancer: the dock grown for six goes back to its height of before
    for _ in range(5):
        win.act_remove_dancer.trigger()
    qtbot.wait(50)
    assert m.n_dancers == 1 and win.timeline_dock.height() == before


def test_six_dancers_in_the_smallest_window_scroll_their_rows_never_squeeze_them(qtbot, home):  # noqa: F811
    """At 800×550 the dock cannot grow enough: the rows keep their least height and a vertical
    scrollbar brings each one into view (the current dancer's at once), where a click reaches it."""
    from PySide6.QtCore import QRect

    win = shown_window(qtbot, (800, 550))
    try:
        win.document.load_demo()
        assert win.wait_idle(300) and win.model.ready, win.errors
        for _ in range(5):
            win.act_add_dancer.trigger()
        qtbot.wait(50)
        m, tl = win.model, win.timeline
        assert tl.rows_scrollbar.isVisible() and m.current_dancer == 5
        t = float(sum(m.bar_time(4))) / 2
        for row in (5, 0, 3):
            if row != m.current_dancer:
                tl.show_row(row)
            qtbot.wait(20)
            visible = QRect(tl.plot.mapTo(tl, tl.plot.rect().topLeft()), tl.plot.size())
            visible.setTop(tl._to_widget(t, 100.0).y())
            visible.setBottom(tl._to_widget(t, -100.0).y())
            top, bottom = tl._to_widget(t, row_top(row)).y(), tl._to_widget(t, row_top(row) - STRIP_H).y()
            assert bottom - top >= tl.row_min_px() - 1 and visible.top() <= top and bottom <= visible.bottom(), row
            _click_row(qtbot, win, t, row)
            assert m.current_dancer == row and m.selected_bar == 4
    finally:
        close_window(win)


def test_a_dancers_name_reads_whole_over_the_first_downbeats_line(demo_window, qtbot):
    """The first downbeat's dashed line, where it crosses a name at the left edge, is drawn under it
    (it used to cross the name's last letter); the play head still over it."""
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QColor

    win = demo_window
    tl = win.timeline
    win.act_add_dancer.trigger()
    win.act_add_dancer.trigger()
    qtbot.wait(50)
    name = tl.names[0]
    box = name.sceneBoundingRect()
    vb = tl.plot.getViewBox()
    across = vb.mapSceneToView(box.center()).x()  # the line moved under the middle of the name
    tl.downbeat.setValue(across)
    tl.playhead.setValue(vb.mapSceneToView(box.center() + QPointF(box.width() / 4, 0)).x())
    qtbot.wait(50)
    img = tl.plot.grab().toImage()
    at = tl.plot.mapFromScene(box.center()).x()
    line = QColor(255, 220, 80).rgb()
    top, bottom = tl.plot.mapFromScene(box.topLeft()).y(), tl.plot.mapFromScene(box.bottomLeft()).y()
    column = [img.pixel(x, y) for x in (at - 1, at, at + 1) for y in range(top + 2, bottom - 1)]
    assert line not in column, "the downbeat's line crosses the name"
    head = tl.plot.mapFromScene(box.center()).x() + int(box.width() / 4)
    reds = [QColor(img.pixel(x, y)) for x in (head - 1, head, head + 1) for y in range(top + 2, bottom - 1)]
    assert any(c.red() > 200 and c.green() < 120 for c in reds), "the play head is hidden by the name"
