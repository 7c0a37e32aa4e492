"""Wall-clock marks of one start-up's steps, printed by ``bench/bench_startup.py``.

``mark(name)`` appends ``(name, time.time())`` to ``MARKS`` (from any thread;
appending is atomic). Nothing reads them in the editor itself: the bench's
watch script prints them, and the bench shows each step in seconds since it
launched the program.
"""
from __future__ import annotations

import time

MARKS: list[tuple[str, float]] = []


def mark(name: str) -> None:
    MARKS.append((name, time.time()))


def mark_first_paint(app) -> None:
    """Mark "first paint" when a widget of the main window is first painted
    (the splash before it does not count)."""
    from PySide6.QtCore import QEvent, QObject

    class _FirstPaint(QObject):
        def eventFilter(self, obj, event):
            if (event.type() == QEvent.Paint and obj.isWidgetType()
                    and obj.window().objectName() == "MainWindow"):
                mark("first paint")
                app.removeEventFilter(self)
            return False

    app._first_paint_filter = _FirstPaint(app)  # kept alive by the application
    app.installEventFilter(app._first_paint_filter)
