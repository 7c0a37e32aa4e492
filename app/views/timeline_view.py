"""The bar timeline: waveform, bars coloured by state, play head, selection.

One row of bars per dancer, top to bottom in the dancers' order; with more than
one, each row carries its dancer's colour and name, and a click on a row makes
that dancer the current one (the candidate panel then searches for it); the
other rows are drawn dimmer. A project of one dancer shows one row, as before
groups. Each row is at least as high as its dancer's name and the waveform keeps
``WAVE_MIN_PX``: the window grows the timeline's dock for the rows
(``window_layout.fit_timeline``), and where it cannot, the rows scroll vertically.

Reads the ProjectModel; selection goes to the model (it is not an edit). A
click on the bar strip selects bars; a click on the waveform or the time ruler
(or a dragged play head) asks for a seek; a dragged first downbeat asks for a
beat grid change (the window turns that into a BeatGridCommand). A new song is
shown whole; the scrollbar under the plot, the wheel and +/- move and zoom,
"Fit song" shows it whole again, and the view follows the play head.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPoint, QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QFontMetrics, QPainter, QPainterPath, QPen, QPicture
from PySide6.QtWidgets import (QGraphicsPathItem, QHBoxLayout, QLabel, QScrollBar, QSizePolicy, QToolButton,
                               QVBoxLayout, QWidget)

from ..models.project import ProjectModel
from .. import i18n
from .timeline_marks import UnsolvedMarks

# Bar strip colours by state.
COLOR_EMPTY = QColor(70, 70, 78)
COLOR_LOCKED = QColor(232, 150, 50)
COLOR_GENERATED = QColor(70, 140, 220)
COLOR_USER_UNLOCKED = QColor(150, 120, 210)
COLOR_SELECTION = QColor(255, 255, 255, 50)
WAVE_COLOR = QColor(150, 200, 160)

STRIP_TOP, STRIP_BOTTOM = -1.15, -1.75  # the first bar strip, in the plot's y units (waveform is -1..1)
ROW_PITCH = 0.7  # one dancer's row below the one before it (a strip and a gap)
ROW_BAND = 0.08  # the dancer's colour along the bottom of its row (more than one dancer)
DIM_OTHERS = 150  # the alpha of the rows of the dancers not being edited
LABEL_COLOR, LABEL_SELECTED = QColor(230, 230, 230), QColor(255, 210, 74)  # bar numbers; the selected bars'
LABEL_GAP_PX = 6  # room between two bar numbers
WAVE_MIN_PX = 48  # the waveform's height (-1..1) at the least, whatever the number of dancers
NAME_MARGIN_PX = 1  # around a dancer's name (Qt's default 4 px made the label taller than a row)
# drawing order: bars, marks and modes (4), bar numbers (5), the first downbeat's line, then the dancers'
# names over it (a name at the left edge stays whole, not crossed by a line that does not move), the play
# head over everything (it moves on; a creator must always see where it is)
Z_DOWNBEAT, Z_NAMES, Z_PLAYHEAD = 19, 19.5, 20
PLOT_MIN_PX = 120  # the plot of one dancer's timeline, as before groups
ROWS_SCROLL_UNITS = 1000  # the rows scrollbar's steps per plot unit


def row_top(row: int) -> float:
    """The top of dancer ``row``'s strip, in the plot's y units (its bottom is ``STRIP_H`` lower)."""
    return STRIP_TOP - row * ROW_PITCH


STRIP_H = STRIP_TOP - STRIP_BOTTOM


def row_at(y: float, n_rows: int):
    """The row whose strip holds ``y`` (plot units), or None (the waveform, a gap, below the rows)."""
    if y > STRIP_TOP:
        return None
    row = int((STRIP_TOP - y) // ROW_PITCH)
    return row if row < n_rows and y >= row_top(row) - STRIP_H else None


def view_bottom(n_rows: int) -> float:
    """The lowest y (plot units) the view shows: under the last of ``n_rows`` rows."""
    return row_top(n_rows - 1) - STRIP_H - 0.05


VIEW_TOP = 1.05  # over the waveform's peak


def bar_color(st) -> QColor:
    if st.segment is None:
        return COLOR_EMPTY
    if st.locked:
        return COLOR_LOCKED
    if st.origin == "generated":
        return COLOR_GENERATED
    return COLOR_USER_UNLOCKED


class _BarsItem(pg.GraphicsObject):
    """All bar rectangles, boundaries and the selection, painted from one QPicture."""

    def __init__(self):
        super().__init__()
        self._picture = QPicture()
        self._rect = QRectF()
        self._locked: list[QRectF] = []  # strip rectangles of locked bars, in data units
        self.keep_clear = None  # callable -> scene rects no padlock may cover (the bar numbers shown)
        self._padlocks: list[QRectF] = []  # scene rects of the padlocks last painted
        self.rows: list[list] = []

    def set_bars(self, bar_beats: Optional[np.ndarray], states, selection):
        """One row of bars (one dancer)."""
        self.set_rows(bar_beats, [(states, None)], 0, selection)

    def set_rows(self, bar_beats: Optional[np.ndarray], rows, current: int, selection):
        """``rows``: ``(states, colour)`` per dancer (colour "#rrggbb", None for a lone dancer);
        ``current``: the row edited, drawn in full colour and outlined where selected."""
        self.prepareGeometryChange()
        self.rows = [list(states) for states, _ in rows]  # the bar states drawn, per row (tests read them)
        pic = QPicture()
        p = QPainter(pic)
        try:
            self._draw_rows(p, bar_beats, rows, current, selection)
        finally:
            p.end()  # never a painter left open on the picture (Qt aborts on its destruction)
        self._picture = pic
        self.update()

    def _draw_rows(self, p: QPainter, bar_beats, rows, current: int, selection) -> None:
        self._locked = []
        if bar_beats is not None and len(bar_beats):
            for row, (states, colour) in enumerate(rows):
                self._paint_row(p, bar_beats, states, row, colour, dim=len(rows) > 1 and row != current)
            bottom = row_top(len(rows) - 1) - STRIP_H
            grid = QPen(QColor(255, 255, 255, 40))
            grid.setCosmetic(True)
            p.setPen(grid)
            for x in np.append(bar_beats[:, 0], bar_beats[-1, 4]):
                p.drawLine(QPointF(float(x), -1.0), QPointF(float(x), 1.0))
            if selection is not None:
                a, b = sorted(selection)
                x0, x1 = float(bar_beats[a, 0]), float(bar_beats[b, 4])
                p.setPen(Qt.NoPen)
                p.setBrush(QBrush(COLOR_SELECTION))
                p.drawRect(QRectF(x0, bottom, x1 - x0, 1.0 - bottom))
                sel = QPen(QColor(255, 255, 255))
                sel.setCosmetic(True)
                sel.setWidth(2)
                p.setPen(sel)
                p.setBrush(Qt.NoBrush)
                top = row_top(current)
                p.drawRect(QRectF(x0, top - STRIP_H, x1 - x0, STRIP_H))
            self._rect = QRectF(float(bar_beats[0, 0]), bottom, float(bar_beats[-1, 4] - bar_beats[0, 0]), 1.0 - bottom)
        else:
            self._rect = QRectF()

    def _paint_row(self, p: QPainter, bar_beats, states, row: int, colour, dim: bool) -> None:
        top = row_top(row)
        bottom = top - STRIP_H
        for i, st in enumerate(states):
            x0, x1 = float(bar_beats[i, 0]), float(bar_beats[i, 4])
            c = QColor(bar_color(st))
            if dim:
                c.setAlpha(DIM_OTHERS)
            p.setPen(Qt.NoPen)
            p.setBrush(QBrush(c))
            p.drawRect(QRectF(x0, bottom, x1 - x0, STRIP_H))
            if st.locked and st.segment is not None:
                self._locked.append(QRectF(x0, bottom, x1 - x0, STRIP_H))
        if colour is not None and len(states):
            p.setBrush(QBrush(QColor(colour)))
            x_end = float(bar_beats[len(states) - 1, 4])
            p.drawRect(QRectF(float(bar_beats[0, 0]), bottom, x_end - float(bar_beats[0, 0]), ROW_BAND))
        pen = QPen(QColor(20, 20, 24))
        pen.setCosmetic(True)
        pen.setWidth(1)
        p.setPen(pen)
        for i in range(len(states)):
            x = float(bar_beats[i, 0])
            p.drawLine(QPointF(x, top), QPointF(x, bottom))

    def paint(self, painter, *args):
        painter.drawPicture(0, 0, self._picture)
        self._padlocks = []
        if self._locked:
            self._paint_padlocks(painter)

    def padlocks(self) -> list[QRectF]:
        """The scene rectangles of the padlocks as last painted (the bar numbers' are
        ``TextItem.sceneBoundingRect()``: the two never intersect)."""
        return list(self._padlocks)

    def _paint_padlocks(self, painter):
        """A small padlock in the corner of each locked bar, so the state does not rest on colour alone.

        Drawn in device pixels (the view stretches data units very differently in x and y).
        Where it would cover a bar number (a narrow window: bars of ~20 px hold
        little more than their number), it is left out: the colour has to do.
        """
        to_device = painter.transform()
        to_scene = to_device.inverted()[0] * self.sceneTransform()
        from_scene = self.sceneTransform().inverted()[0] * to_device
        clear = [from_scene.mapRect(r) for r in (self.keep_clear() if self.keep_clear else [])]
        painter.save()
        painter.resetTransform()
        painter.setRenderHint(QPainter.Antialiasing, True)
        ink = QColor(40, 28, 10)
        for r in self._locked:
            dev = to_device.mapRect(r).normalized()
            if dev.width() < 18 or dev.height() < 12:
                continue  # too narrow at this zoom: the colour has to do
            x = dev.right() - 12.0
            y = dev.center().y() - 1.0
            box = QRectF(x, y - 6.0, 8.0, 11.0)  # shackle top to body bottom
            if any(box.intersects(c) for c in clear):
                continue
            pen = QPen(ink)
            pen.setWidthF(1.6)
            painter.setPen(pen)
            painter.setBrush(Qt.NoBrush)
            painter.drawArc(QRectF(x + 1.5, y - 6.0, 5.0, 7.0), 0, 180 * 16)  # shackle
            painter.setPen(Qt.NoPen)
            painter.setBrush(QBrush(ink))
            painter.drawRoundedRect(QRectF(x, y - 1.5, 8.0, 6.5), 1.2, 1.2)  # body
            self._padlocks.append(to_scene.mapRect(box))
        painter.restore()

    def boundingRect(self):
        return self._rect


class TimelineView(QWidget):
    seekRequested = Signal(float)
    menuRequested = Signal(object)  # QPoint (global): right-click on a bar
    gridRequested = Signal(object, object)  # bpm (or None), first downbeat seconds

    def __init__(self, model: ProjectModel, parent=None):
        super().__init__(parent)
        self.model = model
        self._shown_song = None  # the analysed song the view was last fitted to
        self.setObjectName("TimelineView")
        self.plot = pg.PlotWidget(background=QColor(30, 30, 34))
        self.plot.setFocusPolicy(Qt.StrongFocus)
        self.plot.hideAxis("left")
        self.plot.setMenuEnabled(False)
        self.texts = i18n.Texts(self)
        self.texts.add(self.plot.getPlotItem().getAxis("bottom").setToolTip,
                       lambda: i18n.tr("time (s): click to move the play head"))
        self.plot.setMinimumHeight(PLOT_MIN_PX)
        vb = self.plot.getViewBox()
        vb.setMouseEnabled(x=True, y=False)
        self.plot.hideButtons()  # pyqtgraph's auto-range "A": "Fit song" does that, in words
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        top = QHBoxLayout()
        top.setContentsMargins(4, 0, 4, 0)
        self.legend = QLabel(self)
        self.legend.setObjectName("timelineLegend")
        self.legend.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Preferred)  # small windows: cut, never overlap
        self.texts.add(self.legend.setText, self._legend_html)
        self.texts.add(self.legend.setToolTip, lambda: i18n.tr(
            "Click a bar to select it, shift-click for a range; click the waveform or the time ruler to move the "
            "play head; wheel or +/- to zoom, the scrollbar or a drag to scroll; drag the yellow dashed line to "
            "move the bar grid"))
        self.fit_button = QToolButton(self)
        self.fit_button.setObjectName("fitSongButton")
        self.texts.add(self.fit_button.setText, lambda: i18n.tr("Fit song"))
        self.texts.add(self.fit_button.setToolTip, lambda: i18n.tr("Show the whole song"))
        self.fit_button.setFocusPolicy(Qt.NoFocus)
        self.fit_button.clicked.connect(self.fit_song)
        top.addWidget(self.legend, 1)
        top.addWidget(self.fit_button)
        layout.addLayout(top)
        body = QHBoxLayout()
        body.setContentsMargins(0, 0, 0, 0)
        body.setSpacing(0)
        body.addWidget(self.plot, 1)
        # rows that do not fit a dock the window cannot grow (a small window): scrolled, never squeezed
        self.rows_scrollbar = QScrollBar(Qt.Vertical, self)
        self.rows_scrollbar.setObjectName("timelineRowsScrollBar")
        self.rows_scrollbar.hide()
        self.rows_scrollbar.valueChanged.connect(lambda _v: self._fit_rows())
        body.addWidget(self.rows_scrollbar)
        layout.addLayout(body, 1)
        self.scrollbar = QScrollBar(Qt.Horizontal, self)
        self.scrollbar.setObjectName("timelineScrollBar")
        self.scrollbar.valueChanged.connect(self._scrolled)
        layout.addWidget(self.scrollbar)
        self._syncing = False

        self.wave_hi = pg.PlotDataItem(pen=pg.mkPen(WAVE_COLOR))
        self.wave_lo = pg.PlotDataItem(pen=pg.mkPen(WAVE_COLOR))
        # the fill between them: one polygon made from the same arrays (pyqtgraph's
        # FillBetweenItem rebuilds it from the curves' paths, 25-80 ms per change)
        self.wave_fill = QGraphicsPathItem()
        self.wave_fill.setPen(QPen(Qt.NoPen))
        self.wave_fill.setBrush(pg.mkBrush(WAVE_COLOR.red(), WAVE_COLOR.green(), WAVE_COLOR.blue(), 140))
        self.wave_fill.setZValue(-1)
        for it in (self.wave_fill, self.wave_hi, self.wave_lo):
            self.plot.addItem(it)
        self.bars_item = _BarsItem()
        self.plot.addItem(self.bars_item)
        self.labels: list[pg.TextItem] = []
        self.bars_item.keep_clear = lambda: [t.sceneBoundingRect() for t in self.labels + self.names if t.isVisible()]
        self._picked_labels: set[int] = set()
        self._nudged: set[int] = set()  # bars whose number stands right of the current dancer's name
        self.names: list[pg.TextItem] = []  # the dancers' names at the left of their rows (two dancers or more)

        self.downbeat = pg.InfiniteLine(angle=90, movable=True, pen=pg.mkPen(QColor(255, 220, 80), width=2, style=Qt.DashLine),
                                        hoverPen=pg.mkPen(QColor(255, 240, 150), width=3))
        self.texts.add(self.downbeat.setToolTip, lambda: i18n.tr("First downbeat: drag to move the bar grid"))
        self.downbeat.sigPositionChangeFinished.connect(self._downbeat_moved)
        self.plot.addItem(self.downbeat)
        self.playhead = pg.InfiniteLine(angle=90, movable=True, pen=pg.mkPen(QColor(255, 80, 80), width=2),
                                        hoverPen=pg.mkPen(QColor(255, 150, 150), width=3))
        self.playhead.sigDragged.connect(lambda line: self.seekRequested.emit(max(0.0, float(line.value()))))
        self.plot.addItem(self.playhead)
        self.playhead.setZValue(Z_PLAYHEAD)
        self.downbeat.setZValue(Z_DOWNBEAT)

        self.plot.scene().sigMouseClicked.connect(self._clicked)
        vb.sigXRangeChanged.connect(lambda *_: self._update_view_dependent())
        vb.sigXRangeChanged.connect(lambda *_: self._sync_scrollbar())
        # A narrower window with the same seconds in view: the numbers must thin out again.
        vb.sigResized.connect(lambda *_: self._update_view_dependent())
        vb.sigResized.connect(lambda *_: self._fit_rows())
        self.plot.keyPressEvent = self._key  # keys go to the plot, which has focus after a click

        model.songChanged.connect(self._song_changed)
        model.gridRejected.connect(self._song_changed)  # show the grid in force again
        model.barsChanged.connect(self._bars_changed)
        model.groupChanged.connect(self._bars_changed)  # a mode's followers dance their leader's moves
        model.selectionChanged.connect(self._bars_changed)
        model.dancersChanged.connect(self._dancers_changed)
        model.currentDancerChanged.connect(lambda _i: self._place_labels())
        model.currentDancerChanged.connect(self.show_row)
        self._dancers_changed()
        self._song_changed()
        self.unsolved = UnsolvedMarks(self, row_top, STRIP_H)  # a group's overlaps left: red bars

    def _legend_html(self) -> str:
        items = [(COLOR_EMPTY, i18n.tr("empty")), (COLOR_LOCKED, i18n.tr("set and locked")),
                 (COLOR_GENERATED, i18n.tr("generated")), (COLOR_USER_UNLOCKED, i18n.tr("set, unlocked"))]
        swatch = '<span style="color:{};">&#9632;</span>&nbsp;{}'
        return "&nbsp;&nbsp;&nbsp;".join(swatch.format(c.name(), t) for c, t in items)

    # ------------------------------------------------------------------ model -> view
    def _fit_rows(self):
        """Every dancer's row under the waveform, sharing the height the plot has, but never
        smaller than the least scale (``_px_per_unit``): then the rows scroll under the
        vertical scrollbar. The window grows the dock to ``plot_height_for_rows`` where it
        can (a taller minimum height instead pushed the last rows out of a dock kept small)."""
        n = self.model.n_dancers
        vb = self.plot.getViewBox()
        span = VIEW_TOP - view_bottom(n)
        shown = span if n <= 1 else min(span, vb.height() / self._px_per_unit())  # plot units the view holds
        sb = self.rows_scrollbar
        sb.blockSignals(True)
        sb.setRange(0, int(round((span - shown) * ROWS_SCROLL_UNITS)))
        sb.setPageStep(max(1, int(round(shown * ROWS_SCROLL_UNITS))))
        sb.setSingleStep(int(ROW_PITCH * ROWS_SCROLL_UNITS))
        sb.blockSignals(False)
        sb.setVisible(sb.maximum() > 0)
        top = VIEW_TOP - sb.value() / ROWS_SCROLL_UNITS
        vb.setYRange(top - shown, top, padding=0)

    def show_row(self, row: int) -> None:
        """Scroll the rows (when they do not all fit) so that dancer ``row``'s is in view."""
        sb = self.rows_scrollbar
        if not sb.isVisible():
            return
        shown = sb.pageStep() / ROWS_SCROLL_UNITS
        top = VIEW_TOP - sb.value() / ROWS_SCROLL_UNITS
        hi, lo = row_top(row) + 0.05, row_top(row) - STRIP_H - 0.05
        if hi > top:
            sb.setValue(int(round((VIEW_TOP - hi) * ROWS_SCROLL_UNITS)))
        elif lo < top - shown:
            sb.setValue(int(round((VIEW_TOP - lo - shown) * ROWS_SCROLL_UNITS)))

    def row_min_px(self) -> int:
        """The least height (px) of a dancer's strip: its name, in the names' font, fits in it."""
        font = self.names[0].textItem.font() if self.names else self.font()
        return QFontMetrics(font).height() + 2 * NAME_MARGIN_PX + 2

    def _px_per_unit(self) -> float:
        """The view's least scale (px per plot unit): a row ``row_min_px`` high, the waveform ``WAVE_MIN_PX``."""
        return max(self.row_min_px() / STRIP_H, WAVE_MIN_PX / 2.0)

    def plot_height_for_rows(self) -> int:
        """The plot's height (px) that shows every row at the least scale, with the time axis;
        one dancer: its minimum, as before. The window grows the dock to it where it can
        (``window_layout.fit_timeline``); a lower plot scrolls its rows (``rows_scrollbar``)."""
        n = self.model.n_dancers
        if n <= 1:
            return PLOT_MIN_PX
        axis = self.plot.getPlotItem().getAxis("bottom")
        return int(np.ceil(self._px_per_unit() * (VIEW_TOP - view_bottom(n)))) + int(axis.minimumHeight()) + 4

    def _dancers_changed(self):
        """A dancer added, removed, renamed or moved: the rows, their names and colours again."""
        for t in self.names:
            self.plot.removeItem(t)
        self.names = []
        dancers = self.model.dancers()
        if len(dancers) > 1:
            for row, d in enumerate(dancers):
                t = pg.TextItem(d.name, color=QColor(d.colour), anchor=(0, 0.5), fill=pg.mkBrush(30, 30, 34))
                t.textItem.document().setDocumentMargin(NAME_MARGIN_PX)
                t.setZValue(Z_NAMES)
                self.plot.addItem(t)
                self.names.append(t)
        self._fit_rows()
        self.show_row(self.model.current_dancer)
        self._place_labels()
        self._bars_changed()
        self._place_names()

    def _place_names(self):
        """Each dancer's name at the left edge of the view, on its row (it stays as the view scrolls)."""
        if not self.names:
            return
        (x0, _x1), _ = self.plot.getViewBox().viewRange()
        current = self.model.current_dancer
        for row, t in enumerate(self.names):
            t.setPos(float(x0), row_top(row) - STRIP_H / 2)
            font = t.textItem.font()
            if font.bold() != (row == current):
                font.setBold(row == current)
                t.setFont(font)

    def _place_labels(self):
        """The bar numbers on the current dancer's row."""
        y = row_top(self.model.current_dancer) - STRIP_H / 2
        song = self.model.song
        if song is not None:
            for i, t in enumerate(self.labels):
                t.setPos(float(song.bar_beats[i, 0]), y)
            self._nudged = set()
        self._place_names()
        self._label_bars()  # the numbers beside the name on this row

    def _song_changed(self):
        song = self.model.song
        for t in self.labels:
            self.plot.removeItem(t)
        self.labels = []
        self._picked_labels = set()  # bars whose number is in the selection's colour
        self._nudged = set()
        has = song is not None
        self.downbeat.setVisible(has and self.model.n_bars > 0)
        self.playhead.setVisible(has)
        self.wave_fill.setVisible(has)
        if not has:
            self.wave_hi.setData([], [])
            self.wave_lo.setData([], [])
            self.wave_fill.setPath(QPainterPath())
            self.bars_item.set_bars(None, [], None)
            # an empty timeline still reads as seconds from 0, not an autoscaled range around nothing
            vb = self.plot.getViewBox()
            vb.setLimits(xMin=-1.0, xMax=601.0, minXRange=0.5)
            vb.setXRange(0.0, 40.0, padding=0.01)
            self._shown_song = None
            self._sync_scrollbar()
            return
        dur = float(song.duration)
        vb = self.plot.getViewBox()
        vb.setLimits(xMin=-1.0, xMax=dur + 1.0, minXRange=0.5)
        bb = song.bar_beats
        for i in range(len(bb)):
            t = pg.TextItem(str(i + 1), color=LABEL_COLOR, anchor=(0, 0.5))
            t.setPos(float(bb[i, 0]), row_top(self.model.current_dancer) - STRIP_H / 2)
            t.setZValue(5)
            self.plot.addItem(t)
            self.labels.append(t)
        if len(bb):
            self.downbeat.setValue(float(bb[0, 0]))
        base = self.model.analysed_song
        shown = vb.viewRange()[0]
        if base is not self._shown_song:
            # a new song is shown whole; a grid change keeps the view
            self._shown_song = base
            self.fit_song()
        self._bars_changed()
        if vb.viewRange()[0] == shown:  # else the range's change has drawn the wave already
            self._update_view_dependent()

    def _bars_changed(self):
        song = self.model.song
        if song is None:
            return
        m = self.model
        if any(len(d.bars) != len(song.bar_beats) for d in m.dancers()):
            return  # a project arriving: its dancers before its song (whose change draws them)
        lone = m.n_dancers == 1
        # what each dancer dances: a follower's bars in a mode show the leader's moves (model.danced)
        rows = [(bars, None if lone else d.colour) for d, bars in zip(m.dancers(), m.danced_bars())]
        self.bars_item.set_rows(song.bar_beats, rows, m.current_dancer, m.selection())
        self._place_names()
        self._label_bars()

    def _update_view_dependent(self):
        """Waveform at the pyramid level that fits the visible range; bar numbers
        thinned so they do not overlap (see ``_label_bars``)."""
        song = self.model.song
        if song is None:
            return
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        width_px = max(100, self.plot.width())
        self._draw_wave(song, max(0.0, x0), min(float(song.duration), x1), width_px)
        self._place_names()
        self._label_bars()

    def _label_bars(self):
        """Which bar numbers are shown: every bar where each number fits in its bar,
        else every 2nd, 4th, 8th... (so bars 1, 5, 9, the starts of four-bar phrases,
        are kept the longest), and the selected bars always, in the selection's
        colour, with the numbers they would overlap hidden."""
        song = self.model.song
        if song is None or len(self.labels) != len(song.bar_beats):
            return  # none, or a new grid's numbers not made yet (its songChanged comes next)
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        px_per_s = max(100, self.plot.width()) / max(1e-6, x1 - x0)
        starts = np.asarray(song.bar_beats[: len(self.labels), 0], dtype=np.float64) * px_per_s
        fm = QFontMetrics(self.labels[0].textItem.font())
        need = fm.horizontalAdvance(str(len(self.labels))) + LABEL_GAP_PX  # the widest number, and a gap
        bar_px = float(np.median(np.diff(starts))) if len(starts) > 1 else float(need)
        step = 1
        while step * bar_px < need and step < len(self.labels):
            step *= 2
        shown = np.arange(len(self.labels)) % step == 0
        sel = self.model.selection()
        picked = [] if sel is None else [b for b in sorted(set(sel)) if 0 <= b < len(shown)]
        if len(picked) == 2 and abs(starts[picked[1]] - starts[picked[0]]) < need:
            picked = picked[:1]  # a range: its first and last bar, or the first where both do not fit
        for b in picked:
            shown[np.abs(starts - starts[b]) < need] = False  # no number overlaps a selected one
        shown[picked] = True
        self._clear_of_name(shown)
        changed = False
        for i, t in enumerate(self.labels):
            if t.isVisible() != bool(shown[i]):  # called on every scroll: change only what changes
                t.setVisible(bool(shown[i]))
                changed = True
        if changed:
            self.bars_item.update()  # the padlocks keep clear of the numbers now shown
        for i in set(picked) ^ self._picked_labels:
            self.labels[i].setColor(LABEL_SELECTED if i in picked else LABEL_COLOR)
        self._picked_labels = set(picked)

    def _clear_of_name(self, shown) -> None:
        """The bar numbers the current dancer's name (at the view's left edge, on the same row)
        would cover start right after it instead, inside their own bar; one that no longer fits
        there is hidden (``shown``, changed in place). The others stand on their bar's downbeat."""
        song, vb = self.model.song, self.plot.getViewBox()
        (x0, _x1), _ = vb.viewRange()
        s_per_px = vb.viewPixelSize()[0]
        clear = -np.inf
        if len(self.names) == self.model.n_dancers > 1 and s_per_px > 0:
            name = self.names[self.model.current_dancer]
            clear = float(x0) + (name.textItem.boundingRect().width() + LABEL_GAP_PX / 2) * s_per_px
        bb = song.bar_beats
        y = row_top(self.model.current_dancer) - STRIP_H / 2
        for i in list(self._nudged) + [int(i) for i in np.flatnonzero(bb[: len(self.labels), 0] < clear)]:
            t = self.labels[i]
            x = max(float(bb[i, 0]), clear)
            if x > bb[i, 0] and x + t.textItem.boundingRect().width() * s_per_px > bb[i, 4]:
                shown[i] = False  # no room left in its bar beside the name
            t.setPos(x, y)
            self._nudged.discard(i)
            if x > bb[i, 0]:
                self._nudged.add(i)

    def _draw_wave(self, song, t0: float, t1: float, width_px: int):
        env = song.envelope
        if not env.levels or t1 <= t0:
            return
        # the pyramid level with about one bin per pixel; never the raw samples
        times, mins, maxs = env.span(t0, t1, width_px)
        top = env.levels[-1]
        peak = float(max(np.max(np.abs(top.mins)), np.max(np.abs(top.maxs)), 1e-6))
        hi = np.asarray(maxs, dtype=np.float64) / peak
        lo = np.asarray(mins, dtype=np.float64) / peak
        self.wave_hi.setData(times, hi)
        self.wave_lo.setData(times, lo)
        outline = pg.arrayToQPath(np.concatenate([times, times[::-1]]), np.concatenate([hi, lo[::-1]]))
        outline.closeSubpath()
        self.wave_fill.setPath(outline)

    # ------------------------------------------------------------------ view range
    SCROLL_UNITS = 1000  # scrollbar steps per second of song

    def fit_song(self):
        """Show the whole song (an empty timeline: its first 40 seconds)."""
        song = self.model.song
        end = float(song.duration) if song is not None else 40.0
        self.plot.getViewBox().setXRange(0.0, end, padding=0.01)

    def visible_range(self) -> tuple[float, float]:
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        return float(x0), float(x1)

    def _sync_scrollbar(self):
        song = self.model.song
        x0, x1 = self.visible_range()
        dur = float(song.duration) if song is not None else 0.0
        width = max(x1 - x0, 1e-3)
        self._syncing = True
        try:
            u = self.SCROLL_UNITS
            self.scrollbar.setRange(0, max(0, int(round((dur - width) * u))))
            self.scrollbar.setPageStep(max(1, int(round(width * u))))
            self.scrollbar.setSingleStep(max(1, int(round(width * u / 10))))
            self.scrollbar.setValue(int(round(max(0.0, x0) * u)))
            self.scrollbar.setEnabled(song is not None and dur > width)
        finally:
            self._syncing = False

    def _scrolled(self, value: int):
        if self._syncing:
            return
        x0, x1 = self.visible_range()
        start = value / self.SCROLL_UNITS
        self.plot.getViewBox().setXRange(start, start + (x1 - x0), padding=0)

    # ------------------------------------------------------------------ playback
    def set_play_position(self, t: float):
        if self.playhead.moving:
            return
        self.playhead.setValue(t)
        vb = self.plot.getViewBox()
        (x0, x1), _ = vb.viewRange()
        if t > x1 or t < x0:
            w = x1 - x0
            vb.setXRange(t - 0.1 * w, t + 0.9 * w, padding=0)

    # ------------------------------------------------------------------ gestures
    def _clicked(self, ev):
        """Bar strip: select (shift: a range; right button: the bar menu). Waveform or
        time ruler: move the play head there."""
        if ev.button() not in (Qt.LeftButton, Qt.RightButton) or self.model.song is None:
            return
        vb = self.plot.getViewBox()
        pos = vb.mapSceneToView(ev.scenePos())
        t = float(pos.x())
        axis = self.plot.getPlotItem().getAxis("bottom")
        on_ruler = axis.isVisible() and axis.sceneBoundingRect().contains(ev.scenePos())
        if not (on_ruler or vb.sceneBoundingRect().contains(ev.scenePos())):
            return
        if on_ruler or float(pos.y()) > STRIP_TOP:
            if ev.button() == Qt.LeftButton:
                self.seekRequested.emit(min(max(0.0, t), float(self.model.song.duration)))
            return
        row = row_at(float(pos.y()), self.model.n_dancers)
        bar = self.model.bar_at_time(t)
        if bar is None or row is None:
            return
        self.model.set_current_dancer(row)  # the row clicked is the dancer edited from now
        sel = self.model.selection()
        if ev.button() == Qt.RightButton:
            if bar not in self.model.selected_bars():
                self.model.set_selection(bar)
            sp = ev.screenPos()
            self.menuRequested.emit(QPoint(int(sp.x()), int(sp.y())))
            return
        if ev.modifiers() & Qt.ShiftModifier and sel is not None:
            self.model.set_selection(sel[0], bar)
        else:
            self.model.set_selection(bar)
        if ev.double():
            self.seekRequested.emit(self.model.bar_time(bar)[0])
        self.plot.setFocus()

    def strip_point(self, t: float, row: Optional[int] = None):
        """Widget coordinates of time ``t`` on dancer ``row``'s bar strip (default the
        current dancer's; tests, the monkey test)."""
        row = self.model.current_dancer if row is None else int(row)
        return self._to_widget(t, row_top(row) - STRIP_H / 2)

    def wave_point(self, t: float):
        """Widget coordinates of time ``t`` on the waveform."""
        return self._to_widget(t, 0.5)

    def ruler_point(self, t: float):
        """Widget coordinates of time ``t`` on the time ruler under the plot."""
        axis = self.plot.getPlotItem().getAxis("bottom")
        x = self._to_widget(t, 0.0).x()
        y_scene = axis.sceneBoundingRect().center().y()
        y = self.plot.mapTo(self, self.plot.mapFromScene(QPointF(0.0, y_scene))).y()
        return QPoint(x, y)

    def _to_widget(self, t: float, y: float) -> QPoint:
        scene = self.plot.getViewBox().mapViewToScene(QPointF(float(t), float(y)))
        return self.plot.mapTo(self, self.plot.mapFromScene(scene))

    def select_bar(self, bar: int, extend: bool = False):
        sel = self.model.selection()
        if extend and sel is not None:
            self.model.set_selection(sel[0], bar)
        else:
            self.model.set_selection(bar)
        self.ensure_visible(bar)

    def ensure_visible(self, bar: int):
        if self.model.song is None:
            return
        s, e = self.model.bar_time(bar)
        vb = self.plot.getViewBox()
        (x0, x1), _ = vb.viewRange()
        if s < x0 or e > x1:
            w = x1 - x0
            vb.setXRange(s - 0.3 * w, s + 0.7 * w, padding=0)

    def zoom(self, factor: float):
        vb = self.plot.getViewBox()
        (x0, x1), _ = vb.viewRange()
        c = 0.5 * (x0 + x1)
        half = 0.5 * (x1 - x0) * factor
        vb.setXRange(c - half, c + half, padding=0)

    def _key(self, ev):
        key = ev.key()
        n = self.model.n_bars
        sel = self.model.selection()
        shift = bool(ev.modifiers() & Qt.ShiftModifier)
        if key in (Qt.Key_Left, Qt.Key_Right) and n:
            cur = 0 if sel is None else sel[1]
            cur = max(0, min(n - 1, cur + (1 if key == Qt.Key_Right else -1)))
            self.select_bar(cur, extend=shift)
        elif key in (Qt.Key_Plus, Qt.Key_Equal):
            self.zoom(0.7)
        elif key == Qt.Key_Minus:
            self.zoom(1 / 0.7)
        elif key == Qt.Key_Home and n:
            self.select_bar(0)
        elif key == Qt.Key_End and n:
            self.select_bar(n - 1)
        else:
            pg.PlotWidget.keyPressEvent(self.plot, ev)

    def _downbeat_moved(self, line):
        song = self.model.song
        if song is None:
            return
        t = float(line.value())
        t = min(max(0.0, t), float(song.duration) - 1.0)
        cur = float(song.bar_beats[0, 0]) if self.model.n_bars else 0.0
        if abs(t - cur) < 1e-3:
            return
        self.gridRequested.emit(self.model.grid.get("bpm"), t)
