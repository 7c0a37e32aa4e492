"""What a start shows at once: a small window saying Furitsuke is starting,
painted before the slow imports (numpy, OpenGL, pyqtgraph) of the main window,
closed when the main window appears."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication, QLabel

STYLE = ("#splash { background: #25272f; color: #f0f0f0; border: 2px solid #ffc83d; border-radius: 8px;"
         " padding: 26px 40px; font-size: 16px; }")


def show_splash(app, text: str) -> QLabel:
    label = QLabel(f"<div style='font-size:26px; font-weight:bold'>振付 Furitsuke</div>"
                   f"<div style='margin-top:10px'>{text}</div>")
    label.setObjectName("splash")
    label.setStyleSheet(STYLE)
    label.setAlignment(Qt.AlignCenter)
    label.setWindowFlags(Qt.SplashScreen | Qt.FramelessWindowHint)
    label.adjustSize()
    screen = app.primaryScreen()
    if screen is not None:
        g = screen.availableGeometry()
        label.move(g.center() - label.rect().center())
    label.show()
    label.repaint()
    QApplication.processEvents()
    return label
