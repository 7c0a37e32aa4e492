"""The group on the timeline (issue 26): each mode span as a thin band over its dancers' rows,
and each formation keyframe as a tick on the bar ruler.

A span (``model.group["modes"]``) draws, on the row of every dancer in it, a band along the
top of the row over its bars, in its mode's colour, and once (on its topmost row) a tag with
the mode's name (``wording.mode_abbreviation``: Unison, Mirror, Canon ×2, Group move…); a mirrored dancer's
band is hatched. A keyframe (``model.group["formations"]``) draws a gold triangle in the gap
between the waveform and the first row at its bar's downbeat, and a thin line down the rows.

``ModesLayer(timeline)`` adds its items to the timeline's plot and redraws them when the group,
the song or the dancers change; ``bands()`` and ``ticks()`` say what is drawn (tests).
"""
from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QPainter, QPen, QPicture, QPolygonF

from .. import i18n
from ..wording import mode_abbreviation
from .timeline_view import STRIP_TOP, row_top, STRIP_H

MODE_COLOURS = {"unison": QColor(80, 200, 200), "mirror": QColor(220, 110, 220), "canon": QColor(240, 170, 60),
                "routine": QColor(130, 210, 90)}  # routine: a group move (takes captured together)
KEYFRAME = QColor(255, 210, 74)
BAND_H = 0.12  # plot units: a fifth of a row
TICK_Y = -1.0 - 0.2 * (-1.0 - STRIP_TOP)  # in the triangle, near its base: the gap between the waveform
# (down to -1) and the first row
TICK_PX = 7  # half the triangle's width


class _ModesItem(pg.GraphicsObject):
    def __init__(self):
        super().__init__()
        self._picture = QPicture()
        self._rect = QRectF()
        self.tick_xs: list[float] = []  # the keyframes' downbeats, s
        self.bottom = STRIP_TOP

    def set_drawing(self, bands, tick_xs, rect: QRectF, bottom: float) -> None:
        """``bands``: ``(x0, x1, row, colour, hatched)``; ``tick_xs``: keyframe times (s)."""
        self.prepareGeometryChange()
        pic = QPicture()
        p = QPainter(pic)
        p.setPen(Qt.NoPen)
        for x0, x1, row, colour, hatched in bands:
            r = QRectF(x0, row_top(row) - BAND_H, x1 - x0, BAND_H)
            p.setBrush(QBrush(colour))
            p.drawRect(r)
            if hatched:
                p.setBrush(QBrush(QColor(20, 20, 24), Qt.BDiagPattern))
                p.drawRect(r)
        line = QPen(KEYFRAME)
        line.setCosmetic(True)
        p.setPen(line)
        for x in tick_xs:
            p.drawLine(QPointF(x, STRIP_TOP), QPointF(x, bottom))
        p.end()
        self._picture, self.tick_xs, self._rect, self.bottom = pic, list(tick_xs), rect, bottom
        self.update()

    def paint(self, painter, *args):
        painter.drawPicture(0, 0, self._picture)
        if not self.tick_xs:
            return
        to_device = painter.transform()
        painter.save()
        painter.resetTransform()
        painter.setRenderHint(QPainter.Antialiasing, True)
        painter.setPen(Qt.NoPen)
        painter.setBrush(QBrush(KEYFRAME))
        for x in self.tick_xs:
            top = to_device.map(QPointF(x, -1.0))
            tip = to_device.map(QPointF(x, STRIP_TOP))
            painter.drawPolygon(QPolygonF([QPointF(top.x() - TICK_PX, top.y()), QPointF(top.x() + TICK_PX, top.y()),
                                           QPointF(tip.x(), tip.y())]))
        painter.restore()

    def boundingRect(self):
        return self._rect


class ModesLayer:
    """The mode bands, their tags and the keyframe ticks on ``timeline`` (a ``TimelineView``)."""

    def __init__(self, timeline):
        self.timeline, self.model = timeline, timeline.model
        self.item = _ModesItem()
        self.item.setZValue(4)  # over the bars, under the bar numbers (5) and the names
        timeline.plot.addItem(self.item)
        self.tags: list[pg.TextItem] = []
        m = self.model
        for sig in (m.groupChanged, m.songChanged, m.dancersChanged, m.batchEnded):
            sig.connect(self.refresh)
        timeline.texts.add(self.refresh)  # the tags' words after a language switch

    def bands(self) -> list[tuple]:
        """What is drawn: ``(dancer, first bar, last bar, mode, canon counts, mirrored)`` per band."""
        m = self.model
        if m.song is None:
            return []
        return [(d, s["first"], s["last"], s["mode"], s["canon_counts"], d in s["mirrored"])
                for s in m.group.get("modes", []) for d in s["dancers"]
                if d < m.n_dancers and s["last"] < m.n_bars]

    def ticks(self) -> list[int]:
        """The bars with a formation keyframe, as drawn."""
        m = self.model
        return [] if m.song is None else [f["bar"] for f in m.group.get("formations", []) if f["bar"] < m.n_bars]

    def refresh(self, *_) -> None:
        for t in self.tags:
            self.timeline.plot.removeItem(t)
        self.tags = []
        m = self.model
        song = m.song
        if song is None or not m.n_bars:
            self.item.set_drawing([], [], QRectF(), STRIP_TOP)
            return
        bb = song.bar_beats
        bands = [(float(bb[first, 0]), float(bb[last, 4]), d, MODE_COLOURS[mode], mirrored)
                 for d, first, last, mode, _k, mirrored in self.bands()]
        bottom = row_top(m.n_dancers - 1) - STRIP_H
        rect = QRectF(float(bb[0, 0]), bottom, float(bb[-1, 4] - bb[0, 0]), -1.0 - bottom)
        self.item.set_drawing(bands, [float(bb[b, 0]) for b in self.ticks()], rect, bottom)
        for s in m.group.get("modes", []):
            if s["last"] >= m.n_bars:
                continue
            tag = pg.TextItem(mode_abbreviation(s["mode"], s["canon_counts"]), color=QColor(20, 20, 24),
                              anchor=(0, 0), fill=pg.mkBrush(MODE_COLOURS[s["mode"]]))
            font = tag.textItem.font()
            font.setPointSizeF(max(6.0, font.pointSizeF() * 0.8))
            tag.setFont(font)
            tag.setToolTip(i18n.tr("{mode} on bars {bars}", mode=mode_abbreviation(s["mode"], s["canon_counts"]),
                                   bars=f"{s['first'] + 1}–{s['last'] + 1}"))
            tag.setPos(float(bb[s["first"], 0]), row_top(min(s["dancers"])))
            tag.setZValue(7)
            self.timeline.plot.addItem(tag)
            self.tags.append(tag)
