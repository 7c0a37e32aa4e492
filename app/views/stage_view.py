"""The stage seen from above (issue 26): a metre grid, the front edge towards the audience marked,
and one dot per dancer in its colour, with a tick for its facing and its name.

The view shows spots it is given (``set_spots``: the dancers' places at the play head, or a
formation keyframe's) and says what the creator did: dragging a dot emits ``spotMoved(dancer, x,
z)`` on release, the place snapped to ``SNAP_M``; the presets menu (right click) emits
``presetChosen(name)``; a dot clicked without moving emits ``dancerClicked(i)``; a right
click on a dot also offers contact with each other dancer (``contactToggled(a, b, allowed)``). The pairs allowed to touch are drawn as a line between
their dots (``set_contacts``), a group move's dancers ringed in its colour (``set_group_move``), a
dancer whose root stands past the stage's edge ringed in red, dashed, with how far in its tooltip
(``set_past_edge``: the solver lets the edges go only where nothing on the stage keeps two dancers
apart, record 033), the view widened to keep such a dot in sight, and a caption says what is shown
(``set_caption``: the bar, and whether it holds a keyframe). The document turns the gestures into undoable commands; the view
keeps no state of the project.

Stage axes (``engine.group``): metres on the floor, x to the audience's right, z towards the
audience, facing 0 towards the audience. On screen the audience is at the bottom: x grows to
the right, z downwards.
"""
from __future__ import annotations

import math

from PySide6.QtCore import QPointF, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QFont, QFontMetrics, QPainter, QPen, QPolygonF
from PySide6.QtWidgets import QMenu, QSizePolicy, QWidget

from .. import i18n
from ..wording import preset_label
from .timeline_modes import MODE_COLOURS

SNAP_M = 0.25  # a dragged spot lands on this grid
DOT_RADIUS_PX = 9
MARGIN_PX = 22
BACKGROUND, FLOOR, GRID, FRONT = QColor(28, 30, 34), QColor(44, 47, 54), QColor(70, 74, 84), QColor(240, 200, 80)
CONTACT = QColor(255, 120, 200)  # the line between two dancers allowed to touch
PRESETS = ("line", "v", "diagonal", "circle", "rows")
GROUP_MOVE = MODE_COLOURS["routine"]  # the ring round a group move's dancers, as its band on the timeline
PAST_EDGE = QColor(235, 60, 60)  # the dashed ring round a dancer standing past the stage's edge
NAME_MAX_PX, NAME_GAP_PX, NAME_H_PX = 120, 6, 14  # a name's widest box, the least gap between two, its height


class StageView(QWidget):
    spotMoved = Signal(int, float, float)  # dancer, x m, z m (snapped), on release
    presetChosen = Signal(str)  # a name of PRESETS
    contactToggled = Signal(int, int, bool)  # dancer, other dancer, allowed to touch
    dancerClicked = Signal(int)  # a dot pressed and let go where it was: that dancer

    def __init__(self, parent=None, width_m: float = 10.0, depth_m: float = 8.0):
        super().__init__(parent)
        self.setObjectName("stageView")
        self.setMinimumSize(220, 180)
        self.setSizePolicy(QSizePolicy.Expanding, QSizePolicy.Expanding)
        self.setMouseTracking(True)
        self.width_m, self.depth_m = float(width_m), float(depth_m)
        self.names: list[str] = []
        self.colours: list[str] = []
        self.spots: list[tuple[float, float, float]] = []  # (x, z, facing degrees) per dancer
        self.current = -1  # the dancer whose row is current: drawn with a ring
        self.contacts: list[tuple[int, int]] = []  # pairs allowed to touch: a line between their dots
        self.group_move: list[int] = []  # the dancers in a group move here: ringed in its colour
        self.past_edge: list[float] = []  # per dancer, how far its root stands past the edge, m (0: on the stage)
        self.caption = ""
        self.dragging = -1
        self._drag_at: QPointF | None = None

    def sizeHint(self) -> QSize:
        return QSize(360, 300)

    # ------------------------------------------------------------------ state
    def set_stage(self, width_m: float, depth_m: float) -> None:
        self.width_m, self.depth_m = float(width_m), float(depth_m)
        self.update()

    def set_dancers(self, names, colours) -> None:
        self.names, self.colours = [str(n) for n in names], [str(c) for c in colours]
        self.update()

    def set_spots(self, spots) -> None:
        """The places to draw, ``[(x, z, facing_deg)]`` one per dancer (a drag in progress keeps its dot)."""
        self.spots = [(float(x), float(z), float(f)) for x, z, f in spots]
        self.update()

    def set_current(self, dancer: int) -> None:
        self.current = int(dancer)
        self.update()

    def set_contacts(self, pairs) -> None:
        self.contacts = [tuple(sorted((int(a), int(b)))) for a, b in pairs]
        self.update()

    def set_group_move(self, dancers) -> None:
        self.group_move = sorted(int(d) for d in dancers)
        self.update()

    def set_past_edge(self, metres) -> None:
        """Per dancer, how far past the stage's edge it stands, m (0.0 on the stage): ringed red."""
        self.past_edge = [float(m) for m in metres]
        self.update()

    def set_caption(self, text: str) -> None:
        self.caption = str(text)
        self.update()

    # --------------------------------------------------------------- geometry
    def _scale(self) -> float:
        """Pixels per metre: the whole stage in view with a margin, and any dot past its edges too."""
        w, h = max(self.width() - 2 * MARGIN_PX, 10), max(self.height() - 2 * MARGIN_PX, 10)
        half_w, half_d = self.width_m / 2, self.depth_m / 2
        for x, z, _ in self.spots:  # a dancer past an edge stays in sight, half a metre to spare
            half_w, half_d = max(half_w, abs(x) + 0.5), max(half_d, abs(z) + 0.5)
        return min(w / (2 * half_w), h / (2 * half_d))

    def to_pixel(self, x: float, z: float) -> QPointF:
        s = self._scale()
        return QPointF(self.width() / 2 + x * s, self.height() / 2 + z * s)

    def to_stage(self, p: QPointF) -> tuple[float, float]:
        s = self._scale()
        return (p.x() - self.width() / 2) / s, (p.y() - self.height() / 2) / s

    def snapped(self, p: QPointF) -> tuple[float, float]:
        """The stage place under ``p``, on the ``SNAP_M`` grid and kept on the stage."""
        x, z = self.to_stage(p)
        x = min(max(round(x / SNAP_M) * SNAP_M, -self.width_m / 2), self.width_m / 2)
        z = min(max(round(z / SNAP_M) * SNAP_M, -self.depth_m / 2), self.depth_m / 2)
        return float(x), float(z)

    def dancer_at(self, p: QPointF) -> int:
        """The dancer whose dot is under ``p`` (the nearest within the dot), or -1."""
        best, found = (DOT_RADIUS_PX + 3) ** 2, -1
        for i, (x, z, _) in enumerate(self.spots):
            q = self.to_pixel(x, z)
            d = (q.x() - p.x()) ** 2 + (q.y() - p.y()) ** 2
            if d <= best:
                best, found = d, i
        return found

    # ------------------------------------------------------------------ mouse
    def mousePressEvent(self, ev) -> None:
        if ev.button() == Qt.LeftButton:
            self.dragging = self.dancer_at(ev.position())
            self._drag_at = ev.position() if self.dragging >= 0 else None
        super().mousePressEvent(ev)

    def mouseMoveEvent(self, ev) -> None:
        if self.dragging >= 0:
            self._drag_at = ev.position()
            self.update()
        else:
            i = self.dancer_at(ev.position())
            self.setCursor(Qt.OpenHandCursor if i >= 0 else Qt.ArrowCursor)
            self.setToolTip(self.tip_for(i))
        super().mouseMoveEvent(ev)

    def mouseReleaseEvent(self, ev) -> None:
        if ev.button() == Qt.LeftButton and self.dragging >= 0:
            i, self.dragging, self._drag_at = self.dragging, -1, None
            x, z = self.snapped(ev.position())
            old = self.spots[i]
            self.update()
            if (x, z) != (old[0], old[1]):
                self.spotMoved.emit(i, x, z)
            else:
                self.dancerClicked.emit(i)
        super().mouseReleaseEvent(ev)

    def tip_for(self, i: int) -> str:
        """The hover text of dot ``i``: its name, and how far past the edge it stands."""
        if not 0 <= i < len(self.names):
            return ""
        off = self.past_edge[i] if i < len(self.past_edge) else 0.0
        if off <= 0.0:
            return self.names[i]
        return i18n.tr("{name}: {metres} m past the stage's edge (nothing on it kept the dancers apart)",
                       name=self.names[i], metres=f"{off:.2f}")

    def contextMenuEvent(self, ev) -> None:
        self.menu_at(self.dancer_at(QPointF(ev.pos()))).exec(ev.globalPos())

    def menu_at(self, dancer: int) -> QMenu:
        """The right click's menu: the presets, and on a dot, contact with each other dancer."""
        menu = self.presets_menu()
        if 0 <= dancer < len(self.names):
            menu.addSeparator()
            for j, name in enumerate(self.names):
                if j == dancer:
                    continue
                a = menu.addAction(i18n.tr("Allow contact between {a} and {b}", a=self.names[dancer], b=name))
                a.setCheckable(True)
                a.setChecked(tuple(sorted((dancer, j))) in self.contacts)
                a.toggled.connect(lambda on, j=j: self.contactToggled.emit(dancer, j, bool(on)))
        return menu

    def presets_menu(self) -> QMenu:
        """Formation presets for the selected bar: each emits ``presetChosen``."""
        menu = QMenu(i18n.tr("Formation"), self)
        for name in PRESETS:
            menu.addAction(preset_label(name), lambda n=name: self.presetChosen.emit(n))
        return menu

    # ---------------------------------------------------------------- drawing
    def paintEvent(self, _ev) -> None:
        p = QPainter(self)
        p.setRenderHint(QPainter.Antialiasing)
        p.fillRect(self.rect(), BACKGROUND)
        top_left = self.to_pixel(-self.width_m / 2, -self.depth_m / 2)
        bottom_right = self.to_pixel(self.width_m / 2, self.depth_m / 2)
        p.fillRect(QRectF(top_left, bottom_right), FLOOR)
        p.setPen(QPen(GRID, 1))
        for k in range(int(math.floor(-self.width_m / 2)), int(math.ceil(self.width_m / 2)) + 1):
            p.drawLine(self.to_pixel(k, -self.depth_m / 2), self.to_pixel(k, self.depth_m / 2))
        for k in range(int(math.floor(-self.depth_m / 2)), int(math.ceil(self.depth_m / 2)) + 1):
            p.drawLine(self.to_pixel(-self.width_m / 2, k), self.to_pixel(self.width_m / 2, k))
        p.setPen(QPen(FRONT, 3))
        p.drawLine(self.to_pixel(-self.width_m / 2, self.depth_m / 2), self.to_pixel(self.width_m / 2, self.depth_m / 2))
        places = [self.to_pixel(*self._drawn_at(i)) for i in range(len(self.spots))]
        below = max([bottom_right.y()] + [q.y() + DOT_RADIUS_PX + 12 for q in places if q.y() > bottom_right.y()])
        p.setFont(QFont(self.font().family(), 8))  # the label under the edge, and under any dot past it
        p.drawText(QRectF(0, below + 3, self.width(), MARGIN_PX - 3), Qt.AlignHCenter | Qt.AlignTop,
                   i18n.tr("front (audience)"))
        pen = QPen(CONTACT, 3)
        pen.setStyle(Qt.DashLine)
        p.setPen(pen)
        for a, b in self.contacts:
            if a < len(places) and b < len(places):
                p.drawLine(places[a], places[b])
        for i, (_, _, facing) in enumerate(self.spots):
            self._draw_dancer(p, i, places[i], facing)
        p.setPen(QColor(230, 230, 230))
        for box, text in self.name_boxes(places):
            p.drawText(box, Qt.AlignCenter, text)
        if self.caption:
            p.setPen(QColor(230, 230, 230))
            p.drawText(QRectF(6, 2, self.width() - 12, MARGIN_PX - 4), Qt.AlignLeft | Qt.AlignVCenter, self.caption)
        p.end()

    def _drawn_at(self, i: int) -> tuple[float, float]:
        """Where dot ``i`` is drawn (a dragged one under the mouse, snapped), stage metres."""
        if i == self.dragging and self._drag_at is not None:
            return self.snapped(self._drag_at)
        return self.spots[i][0], self.spots[i][1]

    def _draw_dancer(self, p: QPainter, i: int, c: QPointF, facing_deg: float) -> None:
        colour = QColor(self.colours[i]) if i < len(self.colours) else QColor(200, 200, 200)
        a = math.radians(facing_deg)  # 0 = towards the audience (down the screen), turning from +z to +x
        tip = QPointF(c.x() + math.sin(a) * DOT_RADIUS_PX * 1.9, c.y() + math.cos(a) * DOT_RADIUS_PX * 1.9)
        side = QPointF(math.cos(a) * DOT_RADIUS_PX * 0.7, -math.sin(a) * DOT_RADIUS_PX * 0.7)
        p.setPen(Qt.NoPen)
        p.setBrush(colour)
        p.drawPolygon(QPolygonF([tip, c + side, c - side]))
        p.drawEllipse(c, DOT_RADIUS_PX, DOT_RADIUS_PX)
        if i in self.group_move:
            p.setPen(QPen(GROUP_MOVE, 3))
            p.setBrush(Qt.NoBrush)
            p.drawEllipse(c, DOT_RADIUS_PX + 8, DOT_RADIUS_PX + 8)
        past = i < len(self.past_edge) and self.past_edge[i] > 0.0
        if past:
            pen = QPen(PAST_EDGE, 3)
            pen.setStyle(Qt.DashLine)
            p.setPen(pen)
            p.setBrush(Qt.NoBrush)
            p.drawEllipse(c, DOT_RADIUS_PX + 12, DOT_RADIUS_PX + 12)
        if i == self.current:
            p.setPen(QPen(QColor(255, 255, 255), 2))
            p.setBrush(Qt.NoBrush)
            p.drawEllipse(c, DOT_RADIUS_PX + 4, DOT_RADIUS_PX + 4)

    def name_boxes(self, places: list[QPointF] | None = None) -> list[tuple[QRectF, str]]:
        """Each dancer's name and the box it is drawn in: above its dot (above the red ring when there is
        one), or, where that would run into a name placed before or cover another dot, below it, right or
        left of it, whichever meets least (a line 1.5 m apart in a narrow dock: every other name goes
        under; a column of dots: names beside them). A name above or below that still has no room beside
        its row's neighbours is shortened in its middle ("Da… 1": the end that tells "Dancer 1" from
        "Dancer 2" stays); the tooltip has it whole."""
        if places is None:
            places = [self.to_pixel(*self._drawn_at(i)) for i in range(len(self.spots))]
        places = places[:len(self.names)]
        metrics = QFontMetrics(QFont(self.font().family(), 8))
        ring = [12 if i < len(self.past_edge) and self.past_edge[i] > 0.0 else 0 for i in range(len(places))]
        wanted = [float(min(metrics.horizontalAdvance(self.names[i]), NAME_MAX_PX)) for i in range(len(places))]
        least = [float(metrics.horizontalAdvance(n[:1] + "…" + n[-1:])) for n in self.names[:len(places)]]
        dots = [QRectF(q.x() - DOT_RADIUS_PX, q.y() - DOT_RADIUS_PX, 2 * DOT_RADIUS_PX, 2 * DOT_RADIUS_PX) for q in places]
        placed: dict[int, tuple[QRectF, bool]] = {}  # dancer: (its box at full width, centred over or under its dot)
        for i in sorted(range(len(places)), key=lambda k: places[k].x()):
            c, w, side = places[i], wanted[i], DOT_RADIUS_PX + 4 + ring[i]
            options = [(QRectF(c.x() - w / 2, c.y() - DOT_RADIUS_PX - 18 - ring[i], w, NAME_H_PX), True),
                       (QRectF(c.x() - w / 2, c.y() + 2 * DOT_RADIUS_PX + 2 + ring[i], w, NAME_H_PX), True),  # under the tick
                       (QRectF(c.x() + side, c.y() - NAME_H_PX / 2, w, NAME_H_PX), False),
                       (QRectF(c.x() - side - w, c.y() - NAME_H_PX / 2, w, NAME_H_PX), False)]

            def clashes(option):  # a name shortened to fit counts half; on a dot, a name or out of sight, one
                box, centred = option
                gap = box.adjusted(-NAME_GAP_PX / 2, 0, NAME_GAP_PX / 2, 0)
                n = sum(box.intersects(d) for j, d in enumerate(dots) if j != i) + (not self.rect().contains(box.toRect()))
                for j, (other, other_centred) in placed.items():
                    if gap.intersects(other.adjusted(-NAME_GAP_PX / 2, 0, NAME_GAP_PX / 2, 0)):
                        shortened = (centred and other_centred and abs(places[j].x() - c.x())
                                     >= (least[i] + least[j]) / 2 + NAME_GAP_PX)
                        n += 0.5 if shortened else 1
                return n
            placed[i] = min(options, key=clashes)  # the first of the least: above, if it is free
        boxes = []
        for i, c in enumerate(places):
            box, centred = placed[i]
            room = float(NAME_MAX_PX)
            if centred:
                for j, (other, other_centred) in placed.items():
                    if j != i and other_centred and abs(other.top() - box.top()) < NAME_H_PX:
                        room = min(room, abs(places[j].x() - c.x()) - NAME_GAP_PX)
            text = metrics.elidedText(self.names[i], Qt.ElideMiddle, max(int(room), 0))
            text = "" if text == "…" else text  # no room even for one letter each side: the tooltip names it
            width = min(float(metrics.horizontalAdvance(text)), max(room, 0.0))
            left = c.x() - width / 2 if centred else (box.left() if box.left() > c.x() else box.right() - width)
            boxes.append((QRectF(left, box.top(), width, NAME_H_PX), text))
        return boxes
