"""The main window's layout at any size: a minimum below which it cannot shrink,
docks that go back to figure 3's proportions once there is room again (a
window made small and large again must not stay squashed), a toolbar that
drops its words before any button goes into the overflow, and a saved layout
that is only restored when it is usable.

The window calls ``apply_minimums(win)`` once, ``default_docks(win)`` for the
first layout, ``restore_layout(win, geometry, state)`` on start,
``save_layout(win)`` on close and ``relayout(win)`` from its resize event.
"""
from __future__ import annotations

from PySide6.QtCore import QByteArray, Qt
from PySide6.QtWidgets import QToolBar

MIN_WIDTH, MIN_HEIGHT = 800, 550
LAYOUT_VERSION = 2  # layouts saved before the minimums existed are not restored
PANEL_WIDTH, TIMELINE_HEIGHT = 640, 230  # figure 3: candidates wide enough for six previews, a low timeline
PANEL_SHARE, TIMELINE_SHARE = 0.46, 0.27  # the same, as shares of a small window
PANEL_MIN_WIDTH, TIMELINE_MIN_HEIGHT = 270, 150


def apply_minimums(win) -> None:
    win.setMinimumSize(MIN_WIDTH, MIN_HEIGHT)
    win.panel.setMinimumWidth(PANEL_MIN_WIDTH)
    win.timeline.setMinimumHeight(TIMELINE_MIN_HEIGHT)


def _preferred(win) -> tuple[int, int]:
    return (min(PANEL_WIDTH, int(PANEL_SHARE * win.width())),
            min(TIMELINE_HEIGHT, int(TIMELINE_SHARE * win.height())))


def default_docks(win) -> None:
    panel, timeline = _preferred(win)
    win.resizeDocks([win.panel_dock], [panel], Qt.Horizontal)
    win.resizeDocks([win.timeline_dock], [timeline], Qt.Vertical)


def squashed(win) -> bool:
    """A dock pressed to its minimum while the window has room for more."""
    panel, timeline = _preferred(win)
    narrow = win.panel_dock.isVisible() and not win.panel_dock.isFloating() and \
        win.panel_dock.width() <= win.panel_dock.minimumSizeHint().width() + 4 and panel > PANEL_MIN_WIDTH + 40
    low = win.timeline_dock.isVisible() and not win.timeline_dock.isFloating() and \
        win.timeline_dock.height() <= win.timeline_dock.minimumSizeHint().height() + 4 and \
        timeline > TIMELINE_MIN_HEIGHT + 30
    view = win.centralWidget()
    cramped = view is not None and view.width() <= view.minimumSizeHint().width() + 4 and \
        win.panel_dock.width() > panel + 40
    return narrow or low or cramped


def relayout(win) -> None:
    if squashed(win):
        default_docks(win)
    fit_toolbar(win)


def fit_toolbar(win) -> None:
    """Words beside the icons when they fit, icons alone when not: no action in the overflow."""
    for tb in win.findChildren(QToolBar):
        wide = tb.property("textWidth")  # its width with words, measured once (a Qt property, not our attribute)
        if wide is None:
            tb.setToolButtonStyle(Qt.ToolButtonTextBesideIcon)
            wide = tb.sizeHint().width()
            tb.setProperty("textWidth", wide)
        style = Qt.ToolButtonTextBesideIcon if win.width() >= wide + 8 else Qt.ToolButtonIconOnly
        if tb.toolButtonStyle() != style:
            tb.setToolButtonStyle(style)
            steady_width(tb, win.act_play, getattr(win, "play_texts", ()))


def steady_width(tb: QToolBar, action, texts) -> None:
    """The button of an action whose label changes (Play / Pause) keeps the width
    of its longest label in the toolbar's current style, so nothing beside it shifts."""
    button = tb.widgetForAction(action)
    if button is None or not texts:
        return
    current = action.text()
    button.setMinimumWidth(0)
    button.setMaximumWidth(16777215)
    widths = []
    for text in texts:
        action.setText(text)
        widths.append(button.sizeHint().width())
    action.setText(current)
    button.setFixedWidth(max(widths))


def save_layout(win, settings) -> None:
    if win.width() < MIN_WIDTH or win.height() < MIN_HEIGHT or squashed(win):
        return  # keep the last good one
    settings.setValue("window/geometry", win.saveGeometry())
    settings.setValue("window/state", win.saveState(LAYOUT_VERSION))


def restore_layout(win, geometry, state) -> None:
    if isinstance(geometry, QByteArray):
        win.restoreGeometry(geometry)
        if win.width() < MIN_WIDTH or win.height() < MIN_HEIGHT:
            win.resize(max(win.width(), MIN_WIDTH), max(win.height(), MIN_HEIGHT))
    if isinstance(state, QByteArray):
        win.restoreState(state, LAYOUT_VERSION)  # another version: ignored, the defaults stay
