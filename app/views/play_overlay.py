"""The demo's two cues for its first minute: a big Play button over the main
view, and a hint line above it saying how to begin.

``PlayOverlay`` sits at the bottom centre of the widget it covers, follows that
widget's resizes, and hides itself once pressed (or when the window says so).
The window connects ``clicked`` to its play action. ``Hint`` hides itself
when clicked; the window shows it with the demo and hides it at the first
Search.
"""
from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtWidgets import QLabel, QPushButton, QWidget

from .. import i18n

STYLE = ("#playOverlay { background: rgba(255, 200, 61, 235); color: #1d1d1d; font-size: 20px; font-weight: bold;"
         " border: 2px solid #b58900; border-radius: 10px; padding: 10px 26px; }"
         " #playOverlay:hover { background: rgb(255, 214, 100); }")


class PlayOverlay(QPushButton):
    def __init__(self, covered: QWidget, text: str, short_text: str = "▶"):
        super().__init__(text, covered.parentWidget())
        self._texts = (text, short_text)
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
        self.setText(self._texts[0])
        self.adjustSize()
        if self.width() > g.width() - 24:  # a small view: the arrow alone
            self.setText(self._texts[1])
            self.adjustSize()
        self.move(g.x() + (g.width() - self.width()) // 2, g.y() + g.height() - self.height() - 24)

    def eventFilter(self, obj: QObject, ev: QEvent) -> bool:
        if obj is self._covered and ev.type() in (QEvent.Resize, QEvent.Move) and self.isVisible():
            self._place()
        return False


class Hint(QLabel):
    def __init__(self, parent: QWidget):
        super().__init__(parent)
        self.setObjectName("hint")
        self.setWordWrap(True)
        self.setStyleSheet("#hint { background: #2d4b6e; color: white; padding: 8px; font-size: 13px; }")
        texts = i18n.Texts(self)
        texts.add(self.setText, lambda: i18n.tr(
            "Click a bar, press Search. Drop your own BVH folder and song onto the window to use your own."))
        texts.add(self.setToolTip, lambda: i18n.tr("Click to hide"))
        self.hide()

    def mousePressEvent(self, ev):
        self.hide()
