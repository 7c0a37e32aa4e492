"""The Move Map panel (issue 25 item 1): one point per segment, coloured by a setting, the six
on screen and the marks drawn on it, the search's preference as a heat, a click or a
lasso giving a page from there (one press, undoable), hovering playing the move."""
from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from test_app_support import close_window, demo_song, home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_app_search_marks import demo_window  # noqa: F401
from test_app_workflow import open_demo, window  # noqa: F401

from PySide6.QtCore import QEvent, QPoint, QPointF, Qt  # noqa: E402
from PySide6.QtGui import QColor, QMouseEvent  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.models.move_map import MoveMapModel  # noqa: E402
from app.models.project import ProjectModel  # noqa: E402
from app.views.move_map_panel import QUALITATIVE, MoveMapPanel  # noqa: E402
from app.workers import JobManager  # noqa: E402
from engine.library.store import Library  # noqa: E402
from test_motion_beats import periodic_motion  # noqa: E402


@pytest.fixture
def model(qtbot, home, tmp_path):  # noqa: F811
    m = ProjectModel()
    lib = Library.open(tmp_path / "lib.sqlite")
    for i, bpm in enumerate((100.0, 115.0, 130.0)):
        lib.add_take(periodic_motion(bpm, seconds=12.0, fps=60.0, seed=i), f"takes/t{i}.bvh", bpm=bpm)
    m.set_library(lib, lib.path)
    m.set_song(demo_song())
    yield m
    lib.close()


@pytest.fixture
def panel(qtbot, model):
    jobs = JobManager()
    maps = MoveMapModel(model, jobs)
    p = MoveMapPanel(maps, model)
    qtbot.addWidget(p)
    p.resize(520, 460)
    with qtbot.waitSignal(maps.mapChanged, timeout=180_000):
        p.show()  # showing the panel asks for the map, laid out on a worker
    qtbot.waitExposed(p)
    yield p
    p.close()  # before the library closes: a hover still pending would read it
    jobs.cancel_all()
    assert jobs.wait_idle()


def _scene_point(panel, row):
    xy = panel.maps.map.xy[row]
    return panel.box.mapViewToScene(QPointF(float(xy[0]), float(xy[1])))


def _widget_point(panel, row) -> QPoint:
    return panel.plot.mapFromScene(_scene_point(panel, row))


def _brush_colours(panel) -> set:
    return set(panel.points.colour_names())


def test_one_point_per_segment_coloured_by_the_setting(qtbot, panel, model):
    lib = model.library
    assert len(panel.points.xy) == len(lib)
    assert np.array_equal(panel.maps.map.ids, lib.ids)
    assert _brush_colours(panel) == set(QUALITATIVE[:3])  # one colour per take
    take_of = {s.id: s.take_id for s in lib.segments}
    for name, seg in zip(panel.points.colour_names(), panel.maps.map.ids):
        assert name == QUALITATIVE[take_of[int(seg)] - 1]
    img = panel.plot.grab().toImage()  # the pixels: each point drawn in its take's colour
    seen = {QColor(img.pixel(_widget_point(panel, r))).name() for r in range(len(lib))}
    assert seen == set(QUALITATIVE[:3])
    panel.colour.setCurrentIndex(panel.colour.findData("loudness"))
    loud = _brush_colours(panel)
    assert len(loud) > 3 and not loud & set(QUALITATIVE)
    from app import settings as app_settings
    assert app_settings.settings().value("moveMap/colour") == "loudness"
    panel.colour.setCurrentIndex(panel.colour.findData("tempo"))
    assert len(_brush_colours(panel)) == 3  # three takes, three tempi: the two ends and one between


def test_the_page_marks_and_heat_are_drawn_and_the_pixels_show_them(qtbot, panel, model):
    model.set_selection(0)
    page = model.searches.page(0)
    model.set_session(0, model.searches.entry_with_mark(0, page[0], True)[1])
    rows = panel.maps.rows_of(page)
    assert np.allclose(panel.overlays["page"].data["x"], panel.maps.map.xy[rows, 0])
    assert len(panel.overlays["good"].data) == 1 and len(panel.overlays["bad"].data) == 0
    pref = panel.maps.preference(0)
    assert pref is not None and np.all(pref[rows] == 0) and pref.max() == 1.0
    assert panel.heat.image is not None and panel.heat.image.max() == pytest.approx(1.0)
    img = panel.plot.grab().toImage()
    gold = QColor("#ffc83d")
    p = _widget_point(panel, rows[0])
    near = [QColor(img.pixel(p.x() + dx, p.y() + dy)) for dx in range(-3, 4) for dy in range(-3, 4)]
    assert any(abs(c.red() - gold.red()) < 30 and abs(c.green() - gold.green()) < 30 and c.blue() < 120
               for c in near)  # the star is drawn where the marked move is


def test_a_click_asks_for_a_page_from_the_moves_around_it(qtbot, panel, model):
    model.set_selection(1)
    row = 5
    with qtbot.waitSignal(panel.regionRequested) as got:
        _click(qtbot, panel.plot.viewport(), _widget_point(panel, row))
    ids = got.args[0]
    assert len(ids) == 24 and int(panel.maps.map.ids[row]) in ids


def _send(widget, kind, p, button, buttons, modifiers=Qt.NoModifier):
    ev = QMouseEvent(kind, QPointF(p), QPointF(widget.mapToGlobal(QPoint(p))), button, buttons, modifiers)
    QApplication.sendEvent(widget, ev)


def _click(qtbot, widget, p):
    """A click as the window system sends it (hover first; pyqtgraph reads clicks from press and release)."""
    _send(widget, QEvent.MouseMove, p, Qt.NoButton, Qt.NoButton)
    qtbot.wait(20)
    _send(widget, QEvent.MouseButtonPress, p, Qt.LeftButton, Qt.LeftButton)
    qtbot.wait(20)
    _send(widget, QEvent.MouseButtonRelease, p, Qt.LeftButton, Qt.NoButton)


def _drag(qtbot, widget, points, modifiers=Qt.ShiftModifier):
    """A left-button drag through ``points``, paced (pyqtgraph drops moves closer than its rate limit)."""
    _send(widget, QEvent.MouseMove, points[0], Qt.NoButton, Qt.NoButton, modifiers)
    qtbot.wait(20)
    _send(widget, QEvent.MouseButtonPress, points[0], Qt.LeftButton, Qt.LeftButton, modifiers)
    for p in points[1:]:
        qtbot.wait(15)
        _send(widget, QEvent.MouseMove, p, Qt.NoButton, Qt.LeftButton, modifiers)
    _send(widget, QEvent.MouseButtonRelease, points[-1], Qt.LeftButton, Qt.NoButton, modifiers)


def test_a_lasso_asks_for_a_page_from_the_moves_inside_it(qtbot, panel, model):
    model.set_selection(1)
    xy = panel.maps.map.xy
    port = panel.plot.viewport()
    px = np.array([[q.x(), q.y()] for q in (_widget_point(panel, i) for i in range(len(xy)))], dtype=float)
    r = 50.0  # pixels
    room = (px[:, 0] > r + 5) & (px[:, 0] < port.width() - r - 5) & (px[:, 1] > r + 5) & (px[:, 1] < port.height() - r - 5)
    counts = np.array([(np.linalg.norm(px - p, axis=1) < r).sum() if ok else 0 for p, ok in zip(px, room)])
    centre = px[np.argmax(counts)]  # round the densest spot that has room on the screen
    inside = np.flatnonzero(np.linalg.norm(px - centre, axis=1) < r - 2)
    assert len(inside) >= 3
    ring = [QPoint(int(round(centre[0] + r * np.cos(a))), int(round(centre[1] + r * np.sin(a))))
            for a in np.linspace(0, 2 * np.pi, 40)]
    with qtbot.waitSignal(panel.regionRequested) as got:
        _drag(qtbot, panel.plot.viewport(), ring)
    ids = set(got.args[0])
    want = {int(i) for i in panel.maps.map.ids[inside]}
    assert len(want & ids) >= 0.9 * len(want) and len(ids) <= 1.2 * len(want) + 2
    assert panel.box.lasso_item.path().isEmpty()  # the lasso's line goes once it is drawn


def test_hovering_a_point_plays_that_move(qtbot, panel, model):
    model.set_selection(2)
    row = 7
    panel.hover_scene(_scene_point(panel, row))
    seg = panel.hovered()  # that point's move, or one drawn on the same spot
    assert seg is not None
    xy = panel.maps.map.xy
    assert np.linalg.norm(xy[panel.maps.rows_of([seg])[0]] - xy[row]) <= np.linalg.norm(xy[row] - xy, axis=1)[
        np.arange(len(xy)) != row].min() + 1e-6
    assert panel.preview.isVisible() and panel.preview_label.isVisible()
    far = panel.box.mapViewToScene(QPointF(*(panel.maps.map.xy.max(axis=0) * 3)))
    panel.hover_scene(far)
    assert panel.hovered() is None and not panel.preview.isVisible()


def test_a_page_from_the_map_is_a_press_that_undoes(qtbot, demo_window):
    win, m = demo_window, demo_window.model
    win.move_map_dock.show()
    panel = win.move_map_dock.widget()
    qtbot.waitUntil(lambda: panel.maps.map is not None, timeout=180_000)
    m.set_selection(2)
    assert win.wait_idle(60)
    qtbot.mouseClick(win.panel.cells[0].good, Qt.LeftButton)
    marked = win.panel.cells[0].seg_id
    before = m.session_entry(2).to_json()
    row = int(np.argmax(panel.maps.map.xy[:, 0]))  # the map's right-most move and its neighbours
    near = set(panel.maps.region_near(panel.maps.map.xy[row], 24))
    _click(qtbot, panel.plot.viewport(), _widget_point(panel, row))
    assert win.wait_idle(60)
    entry = m.session_entry(2)
    assert entry.k == 1 and entry.good == [marked] and set(entry.page) <= near and len(entry.page) == 6
    assert win.undo_stack.undoText() == "Moves from the map in bar 3"
    after = entry.to_json()
    win.undo_stack.undo()
    assert m.session_entry(2).to_json() == before
    win.undo_stack.redo()
    assert m.session_entry(2).to_json() == after
    drawn = np.stack([panel.overlays["page"].data["x"], panel.overlays["page"].data["y"]], axis=1)
    want = panel.maps.map.xy[panel.maps.rows_of(entry.page)]
    assert np.allclose(np.sort(drawn, axis=0), np.sort(want, axis=0))  # the six on screen are ringed


def test_the_panel_speaks_japanese(qtbot, demo_window):
    win = demo_window
    panel = win.move_map_dock.widget()
    win.set_language("ja")
    try:
        assert win.move_map_dock.windowTitle() == "動きの地図"
        assert panel.lasso.text() == "投げ縄"
        assert [panel.colour.itemText(i) for i in range(4)] == ["テイク", "ルーティン", "テンポ", "音の大きさ"]
    finally:
        win.set_language("en")
    assert panel.lasso.text() == "Lasso"


def test_the_legend_names_the_takes_in_their_colours(qtbot, panel, model):
    text = panel.legend.text()
    for colour, name in zip(QUALITATIVE, ("t0", "t1", "t2")):
        assert colour in text and name in text
    panel.colour.setCurrentIndex(panel.colour.findData("loudness"))
    assert "quiet" in panel.legend.text() and "loud" in panel.legend.text()


def test_an_import_places_the_new_moves_and_keeps_the_old_ones_where_they_were(qtbot, panel, model):
    from engine.search.map_update import OLD_REACH

    old = panel.maps.map
    lib = model.library
    lib.add_take(periodic_motion(145.0, seconds=8.0, fps=60.0, seed=7), "takes/new.bvh", bpm=145.0)
    model.set_library(lib, lib.path)  # what an import into the open library does
    qtbot.waitUntil(lambda: panel.maps.map is not None and len(panel.maps.map) == len(lib), timeout=120_000)
    new = panel.maps.map
    n = len(old)
    assert new.placed == len(lib) - n > 0 and not new.relaid and np.array_equal(new.ids[:n], old.ids)
    # the old points whose lists the new moves did not enter stay exactly, the others within reach
    same = (np.sort(new.lists[:n], axis=1) == np.sort(old.lists, axis=1)).all(axis=1)
    assert np.array_equal(new.xy[:n][same], old.xy[same])  # (here the new take enters every list)
    assert np.linalg.norm(new.xy[:n] - old.xy, axis=1).max() <= OLD_REACH * np.ptp(old.xy, axis=0).max() * 1.001
    assert np.allclose(panel.points.xy, new.xy)  # the panel draws the updated map


def _slow_map_job(started):
    """A layout that runs until it is cancelled (``started`` set once it runs)."""
    def make(library):
        def job(progress):
            started.set()
            while True:
                progress.check()
                time.sleep(0.01)
        return job
    return make


def test_a_cancelled_layout_says_so_and_lays_out_again(qtbot, model, monkeypatch):
    """The defect: Cancel left "Laying out…" in the panel until the dock was shown again."""
    import app.models.move_map as move_map_model

    real, started = move_map_model.map_job, threading.Event()
    monkeypatch.setattr(move_map_model, "map_job", _slow_map_job(started))
    jobs = JobManager()
    maps = MoveMapModel(model, jobs)
    p = MoveMapPanel(maps, model)
    qtbot.addWidget(p)
    p.show()
    assert started.wait(10)
    assert "Laying out" in p.status.text()
    with qtbot.waitSignal(jobs.jobEnded, timeout=10_000):
        jobs.cancel_all()
    assert "Laying out" not in p.status.text()
    assert p.status.text() == "The map's layout was cancelled."
    assert maps.cancelled and maps.stopped() and maps.map is None
    assert p.again.isVisible() and p.again.text() == "Lay out again"
    model.selectionChanged.emit()  # a later refresh (another bar selected) keeps saying so
    assert p.status.text() == "The map's layout was cancelled."
    monkeypatch.setattr(move_map_model, "map_job", real)
    with qtbot.waitSignal(maps.mapChanged, timeout=180_000):
        qtbot.mouseClick(p.again, Qt.LeftButton)
    assert maps.map is not None and not maps.stopped()
    assert not p.again.isVisible()
    assert p.status.text().startswith(f"{len(model.library)} moves")
    assert jobs.wait_idle()


def test_a_failed_layout_says_why_and_offers_to_lay_out_again(qtbot, model, monkeypatch):
    import app.models.move_map as move_map_model
    from engine.errors import InputError

    def broken(library):
        def job(progress):
            raise InputError(None, "the library's signatures are unreadable")
        return job

    monkeypatch.setattr(move_map_model, "map_job", broken)
    jobs = JobManager()
    maps = MoveMapModel(model, jobs)
    p = MoveMapPanel(maps, model)
    qtbot.addWidget(p)
    with qtbot.waitSignal(maps.layoutStateChanged, timeout=10_000):
        p.show()
    assert "the library's signatures are unreadable" in p.status.text()
    assert "Laying out" not in p.status.text() and p.again.isVisible()
    qtbot.mouseClick(p.again, Qt.LeftButton)  # asked again: "Laying out…", then it fails again and says so
    assert "Laying out" in p.status.text() and not p.again.isVisible()
    qtbot.waitUntil(lambda: "the library's signatures are unreadable" in p.status.text(), timeout=10_000)
    assert p.again.isVisible()
    assert jobs.wait_idle()
