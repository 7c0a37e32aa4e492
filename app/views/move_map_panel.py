"""The Move Map panel: every segment of the library as a point, moves alike near each other.

``MoveMapPanel(maps, model)`` draws the map of ``maps`` (an
``app.models.move_map.MoveMapModel``) with pyqtgraph: one point per segment,
coloured by take, routine, tempo or loudness (the box; QSettings
``moveMap/colour``); on it the selected bar's six candidates (white rings),
its Good marks (gold stars) and Not like this marks (red ✕), every move set in
the dance (cyan diamonds), and the bar's search preference — the score that
ranks its next page — as a soft orange heat under the points. Wheel zooms,
drag pans. A click asks for a page of six from the moves around it, a lasso
(Shift+drag, or drag with **Lasso** on) for a page from the moves inside it:
``regionRequested(ids)``, which the window hands to
``DocumentController.from_map`` (one press, undoable like Search). Resting the
pointer on a point plays that move in the small preview in the corner.
"""
from __future__ import annotations

import html
from typing import Optional

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QPainterPath
from PySide6.QtWidgets import (QComboBox, QGraphicsPathItem, QHBoxLayout, QLabel, QPushButton, QVBoxLayout,
                               QWidget)

from .. import i18n, settings as app_settings, wording
from ..models.move_map import COLOURINGS, MoveMapModel, colour_names, heat_image
from .point_cloud import PointCloud

CLICK_REGION = 24  # moves around a click a page is drawn from
HOVER_PIXELS = 8  # a point this near the pointer is hovered
HOVER_DELAY_MS = 120
PREVIEW_SIZE = 150


def point_size(n: int) -> int:
    """Pixels a side of a point on a map of ``n``: large while few, small when many would hide each other."""
    return 7 if n < 2000 else 5 if n < 20000 else 3

# Twelve colours told apart easily (Tableau's), repeated for more takes.
QUALITATIVE = ["#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
               "#9c755f", "#bab0ac", "#86bcb6", "#d37295"]


def ramp(n: int) -> list[QColor]:
    """``n`` colours from dark blue to yellow (a viridis-like ramp: steps read as more or less)."""
    stops = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float)
    out = []
    for t in np.linspace(0.0, 1.0, n):
        x = t * (len(stops) - 1)
        i = min(int(x), len(stops) - 2)
        c = stops[i] + (stops[i + 1] - stops[i]) * (x - i)
        out.append(QColor(int(c[0]), int(c[1]), int(c[2])))
    return out


def heat_lut() -> np.ndarray:
    """The heat's colours: transparent to a warm orange, ``(256, 4) uint8``."""
    a = np.linspace(0.0, 1.0, 256)
    lut = np.zeros((256, 4), dtype=np.uint8)
    lut[:, 0], lut[:, 1], lut[:, 2] = 255, (200 - 90 * a).astype(np.uint8), 40
    lut[:, 3] = (170 * a ** 1.5).astype(np.uint8)
    return lut


class _MapBox(pg.ViewBox):
    """The map's view: wheel zooms, drag pans, a click or a lasso selects."""

    clickedAt = Signal(float, float)
    lassoed = Signal(object)  # (V, 2) map coordinates

    def __init__(self):
        super().__init__(lockAspect=True, enableMenu=False)
        self.lasso_mode = False
        self._path: list[QPointF] = []
        self.lasso_item = QGraphicsPathItem()
        self.lasso_item.setPen(pg.mkPen("#ffffff", width=1.5, style=Qt.DashLine))
        self.lasso_item.setZValue(100)
        self.addItem(self.lasso_item, ignoreBounds=True)

    def mouseClickEvent(self, ev):
        if ev.button() == Qt.LeftButton:
            p = self.mapSceneToView(ev.scenePos())
            ev.accept()
            self.clickedAt.emit(p.x(), p.y())
        else:
            super().mouseClickEvent(ev)

    def mouseDragEvent(self, ev, axis=None):
        lasso = ev.button() == Qt.LeftButton and (self.lasso_mode or ev.modifiers() & Qt.ShiftModifier)
        if not lasso and not self._path:
            super().mouseDragEvent(ev, axis)
            return
        ev.accept()
        if ev.isStart():
            self._path = [self.mapSceneToView(ev.buttonDownScenePos())]
        self._path.append(self.mapSceneToView(ev.scenePos()))
        path = QPainterPath(self._path[0])
        for p in self._path[1:]:
            path.lineTo(p)
        path.closeSubpath()
        self.lasso_item.setPath(path)
        if ev.isFinish():
            poly = np.array([(p.x(), p.y()) for p in self._path])
            self._path = []
            self.lasso_item.setPath(QPainterPath())
            self.lassoed.emit(poly)


class _Points(pg.ScatterPlotItem):
    """Points that leave clicks to the map's view (a scatter takes a click on a
    point for itself, and looks for it among every point)."""

    def mouseClickEvent(self, ev):
        ev.ignore()


class MoveMapPanel(QWidget):
    regionRequested = Signal(list)  # segment ids: a page of the selected bar from these moves

    def __init__(self, maps, model, parent=None, view_factory=None):
        super().__init__(parent)
        self.maps = maps
        self.model = model
        self._hover_seg: Optional[int] = None
        self._hover_at = None
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        top = QHBoxLayout()
        self.status = QLabel(self)
        self.status.setObjectName("mapStatus")
        top.addWidget(self.status, 1)
        self.again = QPushButton(self)  # a layout cancelled or failed: ask for it again
        self.again.setObjectName("mapLayOutAgain")
        self.again.hide()
        self.again.clicked.connect(lambda: self.maps.ensure())
        top.addWidget(self.again)
        self.colour_label = QLabel(self)
        top.addWidget(self.colour_label)
        self.colour = QComboBox(self)
        self.colour.setObjectName("mapColour")
        for kind in COLOURINGS:
            self.colour.addItem(colour_names(kind), kind)
        saved = str(app_settings.settings().value("moveMap/colour", "take"))
        self.colour.setCurrentIndex(max(0, self.colour.findData(saved)))
        self.colour.currentIndexChanged.connect(self._colour_changed)
        top.addWidget(self.colour)
        self.lasso = QPushButton(self)
        self.lasso.setObjectName("mapLasso")
        self.lasso.setCheckable(True)
        top.addWidget(self.lasso)
        lay.addLayout(top)
        self.legend = QLabel(self)
        self.legend.setObjectName("mapLegend")
        self.legend.setWordWrap(True)
        lay.addWidget(self.legend)

        self.box = _MapBox()
        self.plot = pg.PlotWidget(viewBox=self.box, parent=self)
        self.plot.setObjectName("movePlot")
        self.plot.hideAxis("left")
        self.plot.hideAxis("bottom")
        self.plot.setBackground("#202124")
        lay.addWidget(self.plot, 1)
        self.heat = pg.ImageItem()
        self.heat.setLookupTable(heat_lut())
        self.heat.setZValue(-10)
        self.box.addItem(self.heat)
        self.points = PointCloud()
        self.box.addItem(self.points)
        self.overlays = {
            "dance": _Points(size=9, symbol="d", pen=pg.mkPen("#37d7ff", width=1.5), brush=None),
            "page": _Points(size=13, symbol="o", pen=pg.mkPen("#ffffff", width=2), brush=None),
            "good": _Points(size=15, symbol="star", pen=pg.mkPen("#7a5b00"), brush=pg.mkBrush("#ffc83d")),
            "bad": _Points(size=12, symbol="x", pen=None, brush=pg.mkBrush("#e74c3c")),
        }
        for z, item in enumerate(self.overlays.values()):
            item.setZValue(10 + z)
            self.box.addItem(item)
        self.box.clickedAt.connect(self._clicked)
        self.box.lassoed.connect(self._lassoed)
        self.lasso.toggled.connect(lambda on: setattr(self.box, "lasso_mode", bool(on)))

        if view_factory is None:
            def view_factory(parent):
                from .skeleton_view import SkeletonView
                return SkeletonView(mode="preview", parent=parent)
        self.preview = view_factory(self.plot)
        self.preview.setObjectName("mapPreview")
        self.preview.setFixedSize(PREVIEW_SIZE, PREVIEW_SIZE)
        self.preview.hide()
        self.preview_label = QLabel(self.plot)
        self.preview_label.setObjectName("mapPreviewLabel")
        self.preview_label.setStyleSheet("color: white; background: rgba(0, 0, 0, 140); padding: 1px 4px;")
        self.preview_label.hide()
        self._preview_loop = 1.0
        self._preview_clock = QTimer(self)
        self._preview_clock.setInterval(33)
        self._preview_t = 0.0
        self._preview_clock.timeout.connect(self._preview_tick)
        self._hover_timer = QTimer(self)
        self._hover_timer.setSingleShot(True)
        self._hover_timer.setInterval(HOVER_DELAY_MS)
        self._hover_timer.timeout.connect(self._hover_now)
        self.plot.scene().sigMouseMoved.connect(self._mouse_moved)

        self.texts = i18n.Texts(self)
        self.texts.add(self.colour_label.setText, lambda: i18n.tr("Colour by"))
        self.texts.add(self.again.setText, lambda: i18n.tr("Lay out again"))
        self.texts.add(self.lasso.setText, lambda: i18n.tr("Lasso"))
        self.texts.add(self.lasso.setToolTip,
                       lambda: i18n.tr("Drag round moves to get a page of them (or Shift+drag)"))
        self.texts.add(self._relabel_colours)
        self.texts.add(self._draw_legend)
        self.texts.add(self.refresh)

        maps.mapChanged.connect(self._map_changed)
        maps.layoutStateChanged.connect(self.refresh)
        for signal in (model.selectionChanged, model.barsChanged, model.sessionChanged, model.pageReady,
                       model.batchEnded, model.groupChanged, model.currentDancerChanged, model.dancersChanged):
            signal.connect(self._marks_changed)
        self._map_changed()

    # ------------------------------------------------------------------ drawing
    def showEvent(self, ev):
        super().showEvent(ev)
        self.maps.ensure()  # the map is laid out (or read) only once someone looks at it

    def hideEvent(self, ev):
        self._hover_timer.stop()  # a hidden map previews nothing (the pointer's last rest is moot)
        super().hideEvent(ev)

    def kind(self) -> str:
        return str(self.colour.currentData())

    def _relabel_colours(self):
        for i, kind in enumerate(COLOURINGS):
            self.colour.setItemText(i, colour_names(kind))

    def _colour_changed(self, _i: int):
        app_settings.settings().setValue("moveMap/colour", self.kind())
        self._draw_points()

    def _map_changed(self):
        self._draw_points()
        self._marks_changed()
        if self.maps.map is not None:
            self.box.autoRange(padding=0.02)

    def _palette(self, n: int) -> list[QColor]:
        if self.kind() in ("take", "routine"):
            return [QColor(QUALITATIVE[i % len(QUALITATIVE)]) for i in range(n)]
        return ramp(n)

    def point_colours(self) -> np.ndarray:
        """Every point's colour under the current colouring, ``(N,) uint32`` 0xAARRGGBB."""
        codes, n, _ = self.maps.colours(self.kind())
        palette = np.array([c.rgba() for c in self._palette(n)], dtype=np.uint32)
        return palette[codes]

    def _draw_legend(self):
        """The colours' meaning: each take's or routine's name in its colour (the
        first twelve), or the two ends of tempo or loudness."""
        if self.maps.map is None:
            self.legend.setText("")
            return
        codes, n, labels = self.maps.colours(self.kind())
        palette = self._palette(n)
        if self.kind() in ("take", "routine"):
            parts = [f'<span style="color:{palette[i].name()}">■</span> {html.escape(labels[i])}'
                     for i in range(min(len(labels), len(QUALITATIVE)))]
            if len(labels) > len(QUALITATIVE):
                parts.append("…")
        else:
            steps = "".join(f'<span style="color:{c.name()}">■</span>' for c in palette)
            parts = [f"{html.escape(labels[0])} {steps} {html.escape(labels[1])}"]
        self.legend.setText("&nbsp;&nbsp;".join(parts))

    def _draw_points(self):
        m = self.maps.map
        if m is None or not len(m):
            self.points.clear()
            self.heat.clear()
            self._draw_legend()
            self.refresh()
            return
        self.points.size = point_size(len(m))
        self.points.set_points(m.xy, self.point_colours())
        self._draw_legend()
        self.refresh()

    def _marks_changed(self, *_):
        if self.model.in_batch:
            return
        m = self.maps.map
        bar = self.model.selected_bar
        marked = self.maps.marked(bar)
        for name, item in self.overlays.items():
            rows = marked[name]
            if m is None or not len(rows):
                item.clear()
            else:
                item.setData(pos=m.xy[rows])
        pref = None
        try:
            pref = self.maps.preference(bar)
        except Exception:  # a session the library no longer fits: no heat, the map still shows
            pref = None
        if pref is None or m is None:
            self.heat.clear()
        else:
            img, (x0, y0, w, h) = heat_image(m.xy, pref)
            self.heat.setImage(img, levels=(0.0, 1.0), autoLevels=False)
            self.heat.setRect(x0, y0, w, h)
        self.refresh()

    def refresh(self):
        m = self.maps.map
        lib = self.model.library
        if lib is None or len(lib) == 0:
            text = i18n.tr("Import moves to see the map.")
        elif m is None and self.maps.stopped():
            text = i18n.tr("The map's layout was cancelled.") if self.maps.cancelled else \
                i18n.tr("The map could not be laid out: {error}", error=self.maps.error)
        elif m is None:
            text = i18n.tr("Laying out the map of {count} moves…", count=len(lib))
        else:
            text = i18n.tr("{count} moves", count=len(m))
            if self.model.selected_bar is None:
                text += "  ·  " + i18n.tr("select a bar, then click the map for moves from there")
            else:
                text += "  ·  " + i18n.tr("click or lasso for a page of bar {bar}", bar=self.model.selected_bar + 1)
        self.status.setText(text)
        self.again.setVisible(lib is not None and len(lib) > 0 and m is None and self.maps.stopped())

    # ------------------------------------------------------------------ gestures
    def _clicked(self, x: float, y: float):
        if self.maps.map is None or self.model.selected_bar is None:
            return
        ids = self.maps.region_near((x, y), CLICK_REGION)
        if ids:
            self.regionRequested.emit(ids)

    def _lassoed(self, polygon):
        if self.maps.map is None or self.model.selected_bar is None:
            return
        ids = self.maps.region_in(polygon)
        if ids:
            self.regionRequested.emit(ids)

    def _mouse_moved(self, scene_pos):
        self._hover_at = scene_pos
        self._hover_timer.start()

    def hover_scene(self, scene_pos) -> None:
        """Hover at ``scene_pos`` now (what resting the pointer there does; tests)."""
        self._hover_at = scene_pos
        self._hover_now()

    def _hover_now(self):
        m = self.maps.map
        if m is None or self._hover_at is None or not len(m):
            return self._show_preview(None)
        p = self.box.mapSceneToView(self._hover_at)
        row = int(m.rows_near((p.x(), p.y()), 1)[0])
        near = self.box.mapViewToScene(QPointF(float(m.xy[row, 0]), float(m.xy[row, 1])))
        far = (near - self._hover_at)
        if (far.x() ** 2 + far.y() ** 2) ** 0.5 > HOVER_PIXELS:
            return self._show_preview(None)
        self._show_preview(int(m.ids[row]))

    def hovered(self) -> Optional[int]:
        """The segment the preview plays, or None."""
        return self._hover_seg

    def _show_preview(self, seg: Optional[int]):
        if seg == self._hover_seg:
            return
        self._hover_seg = seg
        model = self.model
        bar = model.selected_bar if model.selected_bar is not None else 0
        motion = None
        if seg is not None and model.ready and bar < model.n_bars:
            try:
                motion = model.previews.fitted_candidate(seg, bar)
                start, end = model.bar_time(bar)
                self._preview_loop = max(end - start, 1e-3)
            except Exception:
                motion = None
        if motion is None:
            self.preview.hide()
            self._preview_clock.stop()
        else:
            self.preview.set_loop(0.0, self._preview_loop)
            self.preview.set_motion(motion)
            self.preview.show()
            self._preview_t = 0.0
            self._preview_clock.start()
        if seg is not None:
            self.preview_label.setText(wording.move_label(model.library, seg))
            self.preview_label.adjustSize()
        self.preview_label.setVisible(seg is not None)
        self._place_preview()

    def _place_preview(self):
        w = self.plot.width()
        self.preview.move(max(0, w - PREVIEW_SIZE - 6), 6)
        self.preview_label.move(max(0, w - self.preview_label.width() - 6), PREVIEW_SIZE + 8)

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._place_preview()

    def _preview_tick(self):
        self._preview_t = (self._preview_t + self._preview_clock.interval() / 1000.0) % self._preview_loop
        self.preview.set_time(self._preview_t)


def move_map_dock(window):
    """The panel in a dock of the main window (its map computed on the document's
    jobs), hidden at first: View ▸ Move Map shows it."""
    maps = MoveMapModel(window.model, window.document.jobs, window)
    panel = MoveMapPanel(maps, window.model, window)
    panel.regionRequested.connect(window.document.from_map)
    dock = window.add_dock(panel, lambda: i18n.tr("Move Map"), "moveMapDock", Qt.RightDockWidgetArea)
    dock.hide()
    return dock
