"""Many small points on a pyqtgraph view, drawn fast enough to pan and zoom 100,000 of them.

``PointCloud`` is a ``pg.GraphicsObject`` that, on each paint, maps every point to
device pixels with the painter's transform (a scale and a shift: the map's
view never rotates), writes each as a small square of its colour into an
image the size of the view (numpy: a few milliseconds for 100,000 points) and
draws that image once. *Why not* ``pg.ScatterPlotItem``: it draws one pixmap
fragment per point, 8–10 frames a second for 100,000 points under Xvfb
(``bench/bench_move_map.py``), against the 30 a smooth pan needs.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF
from PySide6.QtGui import QColor, QImage


class PointCloud(pg.GraphicsObject):
    """``set_points(xy (N, 2), colours (N,) uint32 0xAARRGGBB)``; ``size`` pixels a side."""

    def __init__(self, size: int = 3):
        super().__init__()
        self.size = int(size)
        self.xy = np.zeros((0, 2), dtype=np.float64)
        self.colours = np.zeros(0, dtype=np.uint32)
        self._bounds = QRectF()

    def set_points(self, xy, colours) -> None:
        self.prepareGeometryChange()
        self.xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        self.colours = np.asarray(colours, dtype=np.uint32).reshape(-1)
        if len(self.xy):
            lo, hi = self.xy.min(axis=0), self.xy.max(axis=0)
            self._bounds = QRectF(lo[0], lo[1], max(hi[0] - lo[0], 1e-9), max(hi[1] - lo[1], 1e-9))
        else:
            self._bounds = QRectF()
        self.update()

    def clear(self) -> None:
        self.set_points(np.zeros((0, 2)), np.zeros(0, np.uint32))

    def colour_names(self) -> list[str]:
        """Each point's colour as ``#rrggbb`` (tests)."""
        return [QColor.fromRgba(int(c)).name() for c in self.colours]

    def boundingRect(self) -> QRectF:
        return self._bounds

    def paint(self, painter, *args):
        if not len(self.xy):
            return
        t = painter.transform()
        device = painter.device()
        w, h = device.width(), device.height()
        if w <= 0 or h <= 0:
            return
        x = self.xy[:, 0] * t.m11() + self.xy[:, 1] * t.m21() + t.m31()
        y = self.xy[:, 0] * t.m12() + self.xy[:, 1] * t.m22() + t.m32()
        s = self.size
        xi = np.floor(x).astype(np.int64) - s // 2
        yi = np.floor(y).astype(np.int64) - s // 2
        seen = (xi > -s) & (xi < w) & (yi > -s) & (yi < h)
        # A margin of ``s`` pixels round the image: squares across its edge need no clipping.
        W = w + 2 * s
        at = (yi[seen] + s) * W + (xi[seen] + s)
        c = self.colours[seen]
        buf = np.zeros((h + 2 * s) * W, dtype=np.uint32)
        for dy in range(s):
            for dx in range(s):
                buf[at + (dy * W + dx)] = c  # a later point covers an earlier one, as drawing would
        buf = np.ascontiguousarray(buf.reshape(h + 2 * s, W)[s:s + h, s:s + w])
        img = QImage(buf.data, w, h, 4 * w, QImage.Format_ARGB32_Premultiplied)
        painter.save()
        painter.resetTransform()
        painter.drawImage(0, 0, img)
        painter.restore()
