"""The other dancers of a group in the viewport (issue 26): figures drawn beside the main one, on
the same clock, each tinted in its dancer's colour.

``Companions`` keeps, per figure, the drawn points of every frame (``FigureGeometry.points`` of
its forward kinematics, given by the view) and its tint; ``poses(frame, frac)`` gives each figure's
pose at the main figure's frame (the same song frames: a group's dances are all as long as the
song), interpolated as the main one is.
"""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QFont, QFontMetrics, QPainter

NAME_ABOVE_M = 0.22  # a name's box sits this far above its figure's highest point


def tint_of(colour: str) -> tuple[float, float, float]:
    """A dancer's ``"#rrggbb"`` as the figure shader's tint: its hue at full brightness, lifted a
    little, so the limbs' left/right colours stay readable under it."""
    c = QColor(colour)
    rgb = np.array([c.redF(), c.greenF(), c.blueF()])
    rgb = rgb / max(float(rgb.max()), 1e-6)
    return tuple(float(v) for v in 0.25 + 0.75 * rgb)


class Companions:
    def __init__(self):
        self.points: list[np.ndarray] = []  # (F, P, 3) float32 per figure
        self.tints: list[tuple[float, float, float]] = []

    def __len__(self) -> int:
        return len(self.points)

    def set(self, points: list, colours: list) -> None:
        if len(points) != len(colours):
            raise ValueError(f"{len(points)} figures and {len(colours)} colours")
        self.points = [np.nan_to_num(np.asarray(p, dtype=np.float32)) for p in points]
        self.tints = [tint_of(c) for c in colours]

    def clear(self) -> None:
        self.points, self.tints = [], []

    def poses(self, frame: int, frac: float) -> list:
        """``[(pose (P, 3), tint)]`` at ``frame`` + ``frac`` (each figure's last frame held past its end)."""
        out = []
        for pts, tint in zip(self.points, self.tints):
            last = len(pts) - 1
            i0 = min(max(int(frame), 0), last)
            pose = pts[i0] if frac < 1e-4 or i0 >= last else pts[i0] * (1.0 - frac) + pts[i0 + 1] * frac
            out.append((pose, tint))
        return out

    def framing(self, main: np.ndarray, radius_min: float) -> tuple[np.ndarray, float]:
        """Target and radius (metres) that keep the whole group in view over the dance: every
        figure's points (``main`` the main figure's ``(F, P, 3)``, and the companions'), the
        2nd to 98th percentiles of the frames' extents, so one wild frame does not shrink them."""
        pts = np.concatenate([main[::4]] + [p[::4] for p in self.points], axis=1).astype(np.float64)
        lo = np.percentile(pts.min(axis=1), 2, axis=0)
        hi = np.percentile(pts.max(axis=1), 98, axis=0)
        lo[1] = min(lo[1], 0.0)
        centre = (lo + hi) / 2.0
        radius = float(np.percentile(np.linalg.norm(pts - centre, axis=-1).max(axis=1), 98))
        return centre, max(radius, radius_min)

    def bounds_xz(self, frame: int) -> np.ndarray | None:
        """``(2, 2)`` the floor rectangle (min, max of x and z) every figure's hips are in at ``frame``."""
        if not self.points:
            return None
        hips = np.array([p[min(frame, len(p) - 1), 0, [0, 2]] for p in self.points])
        return np.stack([hips.min(axis=0), hips.max(axis=0)])


def name_anchors(poses) -> np.ndarray:
    """``(N, 3)`` world points a name is drawn at: above each pose's highest point, over its hips."""
    return np.array([[p[0, 0], float(p[:, 1].max()) + NAME_ABOVE_M, p[0, 2]] for p in poses], dtype=np.float64)


def paint_names(widget, names, at_px) -> None:
    """Each ``(name, colour)`` of ``names`` on a dark box centred on its point of ``at_px``
    (``(N, 2)`` widget pixels), in its dancer's colour: the viewport's name labels, painted over
    the GL scene (one QPainter pass for the one viewport)."""
    font = QFont(widget.font())
    font.setBold(True)
    fm = QFontMetrics(font)
    p = QPainter(widget)
    p.setRenderHint(QPainter.Antialiasing)
    p.setRenderHint(QPainter.TextAntialiasing)
    p.setFont(font)
    for (text, colour), (x, y) in zip(names, at_px):
        w, h = fm.horizontalAdvance(text) + 10, fm.height() + 4
        box = QRectF(float(x) - w / 2.0, float(y) - h, w, h)
        p.setPen(Qt.NoPen)
        p.setBrush(QColor(0, 0, 0, 150))
        p.drawRoundedRect(box, 3, 3)
        p.setPen(QColor.fromRgbF(*tint_of(colour)))
        p.drawText(QPointF(box.left() + 5, box.top() + 2 + fm.ascent()), text)
    p.end()
