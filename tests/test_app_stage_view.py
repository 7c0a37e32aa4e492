"""The stage view (issue 26, pytest-qt): dots where the spots are, each in its dancer's colour, a
tick towards its facing, the front edge towards the audience at the bottom; a dragged dot says where
it went (snapped to the grid, kept on the stage), and nothing when it was dropped where it was; the
presets menu names each formation."""
from __future__ import annotations

import pytest

from test_app_support import home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import QPoint, QPointF, QRectF, Qt  # noqa: E402
from PySide6.QtGui import QColor  # noqa: E402
from PySide6.QtTest import QTest  # noqa: E402

from app.views.stage_view import DOT_RADIUS_PX, FRONT, MARGIN_PX, PRESETS, SNAP_M, StageView  # noqa: E402

COLOURS = ["#e69f00", "#56b4e9", "#009e73"]


@pytest.fixture
def view(qtbot, home):  # noqa: F811
    v = StageView(width_m=10.0, depth_m=8.0)
    qtbot.addWidget(v)
    v.resize(500, 420)
    v.set_dancers(["Aoi", "Ben", "Chika"], COLOURS)
    v.set_spots([(-2.0, 0.0, 0.0), (0.0, -1.0, 90.0), (2.0, 1.5, 180.0)])
    v.show()
    qtbot.waitExposed(v)
    return v


def _pixel(img, p: QPointF) -> QColor:
    return QColor(img.pixel(int(round(p.x())), int(round(p.y()))))


def test_each_dot_is_drawn_in_its_colour_where_its_spot_is(view):
    img = view.grab().toImage()
    for (x, z, _), colour in zip(view.spots, COLOURS):
        got = _pixel(img, view.to_pixel(x, z))
        want = QColor(colour)
        assert abs(got.red() - want.red()) + abs(got.green() - want.green()) + abs(got.blue() - want.blue()) < 30
    assert view.to_pixel(0.0, 1.5).y() > view.to_pixel(0.0, -1.0).y()  # towards the audience is down


def test_the_facing_tick_points_the_way_the_dancer_faces(view):
    img = view.grab().toImage()
    ben = view.to_pixel(0.0, -1.0)  # facing 90°: towards +x, to the right on screen
    ahead, behind = QPointF(ben.x() + 1.6 * DOT_RADIUS_PX, ben.y()), QPointF(ben.x() - 1.6 * DOT_RADIUS_PX, ben.y())
    assert _pixel(img, ahead) == QColor(COLOURS[1]) and _pixel(img, behind) != QColor(COLOURS[1])


def test_the_front_edge_is_marked_at_the_bottom_of_the_stage(view):
    img = view.grab().toImage()
    edge = view.to_pixel(0.0, view.depth_m / 2)
    assert _pixel(img, QPointF(edge.x(), edge.y())).rgb() == FRONT.rgb()


def test_dragging_a_dot_says_where_it_went_snapped_and_on_the_stage(qtbot, view):
    moved = []
    view.spotMoved.connect(lambda i, x, z: moved.append((i, x, z)))
    start = view.to_pixel(-2.0, 0.0).toPoint()
    end = view.to_pixel(-0.93, 2.12).toPoint()
    QTest.mousePress(view, Qt.LeftButton, Qt.NoModifier, start)
    QTest.mouseMove(view, end)
    QTest.mouseRelease(view, Qt.LeftButton, Qt.NoModifier, end)
    assert moved and moved[-1][0] == 0
    _, x, z = moved[-1]
    assert (x / SNAP_M).is_integer() and (z / SNAP_M).is_integer()
    assert abs(x - -0.93) <= SNAP_M / 2 + 0.05 and abs(z - 2.12) <= SNAP_M / 2 + 0.05
    off = QPoint(view.width() - 2, view.height() - 2)  # beyond the stage's corner: kept on it
    QTest.mousePress(view, Qt.LeftButton, Qt.NoModifier, view.to_pixel(2.0, 1.5).toPoint())
    QTest.mouseRelease(view, Qt.LeftButton, Qt.NoModifier, off)
    assert moved[-1] == (2, view.width_m / 2, view.depth_m / 2)


def test_a_dot_dropped_where_it_was_or_a_press_on_the_floor_says_nothing(qtbot, view):
    moved = []
    view.spotMoved.connect(lambda *a: moved.append(a))
    at = view.to_pixel(0.0, -1.0).toPoint()
    QTest.mouseClick(view, Qt.LeftButton, Qt.NoModifier, at)
    QTest.mouseClick(view, Qt.LeftButton, Qt.NoModifier, view.to_pixel(4.0, -3.5).toPoint())
    assert moved == []


def test_the_presets_menu_offers_each_formation(qtbot, view):
    chosen = []
    view.presetChosen.connect(chosen.append)
    menu = view.presets_menu()
    actions = menu.actions()
    assert [a.text() for a in actions] == ["Line", "V", "Diagonal", "Circle", "Two rows"]
    for a in actions:
        a.trigger()
    assert chosen == list(PRESETS)


def test_the_presets_read_in_japanese(qtbot, view):
    from app import i18n

    try:
        i18n.switch("ja")
        assert [a.text() for a in view.presets_menu().actions()] == ["横一列", "V字", "斜め一列", "円", "二列"]
    finally:
        i18n.switch("en")


def test_a_dancer_past_the_edge_is_ringed_red_kept_in_sight_and_its_tooltip_says_how_far(view):
    from app.views.stage_view import PAST_EDGE

    inside = view.to_pixel(0.0, -1.0)
    ring_at = lambda c: QPointF(c.x() + DOT_RADIUS_PX + 12, c.y())  # noqa: E731  (the dashed ring's right side)
    img = view.grab().toImage()
    assert _pixel(img, ring_at(inside)) != PAST_EDGE  # nobody past the edge: no red ring
    view.set_spots([(-2.0, 0.0, 0.0), (0.0, -1.0, 90.0), (6.4, 1.5, 180.0)])  # Chika 1.4 m past the right edge
    view.set_past_edge([0.0, 0.0, 1.4])
    chika = view.to_pixel(6.4, 1.5)
    assert MARGIN_PX - 1 <= chika.x() + DOT_RADIUS_PX <= view.width() - MARGIN_PX + 1  # the view widened to show her
    img = view.grab().toImage()
    assert _pixel(img, ring_at(chika)) == PAST_EDGE
    assert _pixel(img, ring_at(view.to_pixel(0.0, -1.0))) != PAST_EDGE
    assert view.tip_for(2) == "Chika: 1.40 m past the stage's edge (nothing on it kept the dancers apart)"
    assert view.tip_for(1) == "Ben"
    from app import i18n

    try:
        i18n.switch("ja")
        assert view.tip_for(2).startswith("Chika：ステージの端から 1.40 m 外")
    finally:
        i18n.switch("en")


def _names_apart(view, names):
    boxes = view.name_boxes()
    dots = [view.to_pixel(x, z) for x, z, _ in view.spots]
    for k, (a, _) in enumerate(boxes):
        for b, _ in boxes[k + 1:]:
            assert not a.adjusted(-2, 0, 2, 0).intersects(b), (a, b)
        for j, d in enumerate(dots):
            r = DOT_RADIUS_PX - 1
            assert j == k or not a.intersects(QRectF(d.x() - r, d.y() - r, 2 * r, 2 * r)), f"name {k} covers dot {j}"
    for (_, text), name in zip(boxes, names):
        assert text.startswith("D") and text.endswith(name[-1]), text
    return boxes


def test_names_in_a_narrow_view_never_run_into_each_other_and_keep_the_end_that_tells_them_apart(qtbot, view):
    """A line 1.5 m apart in the stage dock at its narrowest, and a column of dots: names go under their
    dots or beside them, never on a name or a dot; where a row still has no room they are shortened in
    their middle. In a wide view the names are whole and above their dots."""
    view.resize(view.minimumSize())
    qtbot.waitUntil(lambda: view.width() == view.minimumWidth())
    names = ["Dancer 1", "Dancer 2", "Dancer 3"]
    view.set_dancers(names, COLOURS)
    view.set_spots([(-1.5, 0.0, 0.0), (0.0, 0.0, 0.0), (1.5, 0.0, 0.0)])
    boxes = _names_apart(view, names)
    assert boxes[1][0].top() > view.to_pixel(0.0, 0.0).y() > boxes[0][0].bottom()  # under, and above
    img = view.grab().toImage()  # nothing drawn between dancer 1's name and the dot beside it
    gap = QPointF(boxes[0][0].center().x(), boxes[0][0].bottom() + 1)
    assert _pixel(img, gap).rgb() != QColor(230, 230, 230).rgb()
    view.set_spots([(-0.5, 1.5, 0.0), (0.0, 0.25, 0.0), (0.75, -0.5, 45.0)])  # a column, as mid-transition
    _names_apart(view, names)

    six = [f"Dancer {k + 1}" for k in range(6)]
    view.set_dancers(six, COLOURS * 2)
    view.set_spots([(-3.75 + 1.5 * k, 0.0, 0.0) for k in range(6)])
    boxes = _names_apart(view, six)
    assert any(text != name for (_, text), name in zip(boxes, six))  # shortened, not dropped

    view.set_dancers(names, COLOURS)
    view.set_spots([(-1.5, 0.0, 0.0), (0.0, 0.0, 0.0), (1.5, 0.0, 0.0)])
    view.resize(900, 600)
    qtbot.waitUntil(lambda: view.width() == 900)
    wide = _names_apart(view, names)
    assert [t for _, t in wide] == names and all(b.bottom() < view.to_pixel(0.0, 0.0).y() for b, _ in wide)
