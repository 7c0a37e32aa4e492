"""Issue 27 item 15a, "the viewport goes blank behind some modal dialogs": what the X
server shows (QScreen.grabWindow, not the widget's own grab) while Export…, Beat Grid…
and Project Settings… run their modal loops, opened from their actions as a user does.

Not reproduced (Xvfb 1600×1000×24, Mesa llvmpipe, with and without the application's
default surface format and shared contexts, from the menu, during playback, after
moving the dialog or resizing the window): this guards it. The part of the viewport the
dialog leaves uncovered must still show the figure as it was before the dialog opened.
"""
from __future__ import annotations

import numpy as np
import pytest

from test_app_support import HAS_DISPLAY, close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM)

pytestmark = pytest.mark.gl

if not HAS_DISPLAY:
    pytest.skip('needs a display with OpenGL: run under xvfb-run -a -s "-screen 0 1600x1000x24" python -m pytest',
                allow_module_level=True)

from PySide6.QtCore import QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.views.main_window import MainWindow  # noqa: E402
from test_app_gl_view import pixels  # noqa: E402


@pytest.fixture
def demo(qtbot, home):
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    win.resize(1400, 900)
    win.show()
    qtbot.waitExposed(win)
    win.document.load_demo()
    assert win.wait_idle(300)
    qtbot.waitUntil(lambda: win.viewport.motion() is not None, timeout=60000)
    yield win
    close_window(win)


def _on_screen(view) -> np.ndarray:
    """The viewport's pixels as the X server has them (under any window on top)."""
    screen = QApplication.primaryScreen().grabWindow(0)
    top = view.mapToGlobal(view.rect().topLeft())
    return pixels(screen.toImage())[top.y(): top.y() + view.height(), top.x(): top.x() + view.width()]


def _uncovered(view, dialog) -> np.ndarray:
    """``(H, W)`` bool: the viewport's pixels the dialog's frame does not cover."""
    mask = np.ones((view.height(), view.width()), bool)
    top = view.mapToGlobal(view.rect().topLeft())
    r = dialog.frameGeometry()
    x0, y0 = max(r.x() - top.x(), 0), max(r.y() - top.y(), 0)
    x1, y1 = max(r.x() + r.width() - top.x(), 0), max(r.y() + r.height() - top.y(), 0)
    mask[y0:y1, x0:x1] = False
    return mask


@pytest.mark.parametrize("action", ["act_export", "act_grid", "act_settings"])
def test_the_viewport_stays_drawn_behind_a_modal_dialog(qtbot, demo, action):
    view = demo.viewport
    demo.play_overlay.hide()  # the big Play sits on the viewport: leave the figure alone in view
    qtbot.wait(200)
    before = _on_screen(view)
    assert before.std() > 15, "the viewport is blank before any dialog"
    seen = {}

    def look():
        dialog = QApplication.activeModalWidget()
        try:
            seen["dialog"] = type(dialog).__name__ if dialog is not None else None
            if dialog is not None:
                for _ in range(10):
                    QApplication.processEvents()
                seen["during"], seen["mask"] = _on_screen(view), _uncovered(view, dialog)
        finally:
            if dialog is not None:
                dialog.reject()

    demo.prompter.interactive = True  # Export asks only in an interactive window
    try:
        QTimer.singleShot(600, look)
        getattr(demo, action).trigger()  # returns when look() has closed the dialog
    finally:
        demo.prompter.interactive = False
    assert seen.get("dialog") is not None, f"{action} opened no modal dialog"
    during, mask = seen["during"], seen["mask"]
    assert mask.mean() > 0.3, "the dialog covers the viewport: nothing to compare"
    assert during[mask].std() > 15, f"the viewport is blank behind {seen['dialog']}"
    changed = np.abs(during - before).sum(axis=-1)[mask] > 60
    assert changed.mean() < 0.02, f"{changed.mean():.1%} of the uncovered viewport changed behind {seen['dialog']}"
