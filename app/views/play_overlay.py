"""The demo's two cues for its first minute: a big Play button over the main
view, and a hint line above it saying how to begin.

``PlayOverlay`` sits at the bottom centre of the widget it covers, unless that
would hide part of the figure (``keep_clear()``: a QRegion in the covered
widget's pixels, e.g. ``SkeletonView.figure_region``): then at the first of
the other edges and corners that leaves the figure whole, with the arrow alone
when the words do not fit anywhere. It follows that widget's resizes, and
hides itself once pressed (or when the window says so). The window connects
``clicked`` to its play action. ``Hint`` hides itself when clicked; the window
shows it with the demo and hides it at the first Search.
"""
from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, QPoint, QRect, Qt, QTimer
from PySide6.QtWidgets import QLabel, QPushButton, QWidget

from .. import i18n

STYLE = ("#playOverlay { background: rgba(255, 200, 61, 235); color: #1d1d1d; font-size: 20px; font-weight: bold;"
         " border: 2px solid #b58900; border-radius: 10px; padding: 10px 26px; }"
         " #playOverlay:hover { background: rgb(255, 214, 100); }")


MARGIN = 24  # px from the covered widget's edges


def _area(r: QRect) -> int:
    return max(r.width(), 0) * max(r.height(), 0) if r.isValid() else 0


class PlayOverlay(QPushButton):
    def __init__(self, covered: QWidget, text: str, short_text: str = "▶", keep_clear=None):
        super().__init__(text, covered.parentWidget())
        self._texts = (text, short_text)
        self._keep_clear = keep_clear  # () -> QRegion | None, in the covered widget's pixels
        self.setObjectName("playOverlay")
        self.setStyleSheet(STYLE)
        self.setCursor(Qt.PointingHandCursor)
        self.setFocusPolicy(Qt.NoFocus)  # Space stays play/pause for the window
        self._covered = covered
        covered.installEventFilter(self)
        self.clicked.connect(self.hide)
        self.hide()

    def set_texts(self, text: str, short_text: str = "▶"):
        self._texts = (text, short_text)
        if self.isVisible():
            self._place()

    def show_over(self):
        self._place()
        self.show()
        self.raise_()

    def _place(self):
        g = self._covered.geometry()
        clear = self._keep_clear() if self._keep_clear is not None else None
        best = None  # (overlap, text, position in the covered widget)
        for text in self._texts:
            self.setText(text)
            self.adjustSize()
            if self.width() > g.width() - 2 * MARGIN:
                continue  # a small view: the arrow alone
            for pos in self._spots(g.width(), g.height()):
                box = QRect(pos, self.size())
                overlap = 0 if clear is None else _area(clear.intersected(box).boundingRect())
                if best is None or overlap < best[0]:
                    best = (overlap, text, pos)
                if overlap == 0:
                    break
            if best is not None and best[0] == 0:
                break
        if best is None:
            best = (0, self._texts[-1], QPoint(MARGIN, MARGIN))
        self.setText(best[1])
        self.adjustSize()
        self.move(g.topLeft() + best[2])

    def _spots(self, w: int, h: int):
        """Where the button may sit, best first: bottom centre, then the corners and the top."""
        bw, bh = self.width(), self.height()
        left, centre, right = MARGIN, (w - bw) // 2, w - bw - MARGIN
        top, bottom = MARGIN, h - bh - MARGIN
        return [QPoint(centre, bottom), QPoint(left, bottom), QPoint(right, bottom),
                QPoint(left, top), QPoint(right, top), QPoint(centre, top)]

    def eventFilter(self, obj: QObject, ev: QEvent) -> bool:
        if obj is self._covered and ev.type() in (QEvent.Resize, QEvent.Move) and self.isVisible():
            # once the view has handled its resize (its camera reframes the figure)
            QTimer.singleShot(0, self, self._place)
        return False


class Hint(QLabel):
    def __init__(self, parent: QWidget):
        super().__init__(parent)
        self.setObjectName("hint")
        self.setWordWrap(True)
        self.setStyleSheet("#hint { background: #2d4b6e; color: white; padding: 8px; font-size: 13px; }")
        texts = i18n.Texts(self)
        texts.add(self.setText, lambda: i18n.tr(
            "Click a bar, press Search. To use your own, drop motion files (BVH, VMD) or a folder of them, and a song, onto the window."))
        texts.add(self.setToolTip, lambda: i18n.tr("Click to hide"))
        self.hide()

    def mousePressEvent(self, ev):
        self.hide()
