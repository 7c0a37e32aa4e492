"""The main window's layout at any size: a minimum below which it cannot shrink,
docks that go back to figure 3's proportions once there is room again (a
window made small and large again must not stay squashed), a toolbar that
drops its words before any button goes into the overflow, and a saved layout
that is only saved, and only restored, when it is sane for the window's size.

Sane (``sane(win)``): no dock pressed to its minimum while there is room for
more, the viewport not cramped by a wide panel, and the candidate cards wide
enough for their "Good" word whenever the default layout at this size gives
them that. Docks still at the default proportions of the old size follow the
window (a window made larger gets larger cards, not a larger viewport only).

The window calls ``apply_minimums(win)`` once, ``default_docks(win)`` for the
first layout, ``restore_layout(win, geometry, state)`` on start,
``save_layout(win)`` on close, ``relayout(win, old_size)`` from its resize
event (the first one, at show, drops a restored layout that is not sane) and
``fit_timeline(win)`` when the dancers change: the timeline's rows keep a least
height each (``TimelineView.plot_height_for_rows``) and the dock grows to hold them.
"""
from __future__ import annotations

from PySide6.QtCore import QByteArray, QSize, Qt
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


FOLLOW_SLACK = 4  # px: docks this close to the old size's defaults were laid out by us, not by hand


def _preferred(win, size: QSize | None = None) -> tuple[int, int]:
    """The default panel width and timeline height (px) for the window's size (or ``size``)."""
    size = win.size() if size is None else size
    return (min(PANEL_WIDTH, int(PANEL_SHARE * size.width())),
            max(min(TIMELINE_HEIGHT, int(TIMELINE_SHARE * size.height())), _rows_height(win)))


ROWS_SLACK = 12  # px over the timeline's least height: the dock at the default is not "pressed to its minimum"


def _rows_height(win) -> int:
    """The timeline dock's height that gives every dancer's row its least height (two dancers or more)."""
    if win.model.n_dancers <= 1:
        return 0
    tl = win.timeline  # under the dock's title: the legend, the plot at its least height, the scrollbar
    return tl.y() + tl.layout().itemAt(0).sizeHint().height() + tl.plot_height_for_rows() + \
        tl.scrollbar.sizeHint().height() + ROWS_SLACK


def fit_timeline(win) -> None:
    """Dancers added or removed: a docked timeline lower than its rows need grows to the default
    height for them; one still at the height grown for more dancers goes back to the default
    (one dancer again: as before); one the creator made taller stays as it is."""
    dock = win.timeline_dock
    if not _docked(dock):
        return
    # the heights fit_timeline gave it (a Qt property, not our attribute): several, as dancers removed
    # one after the other in one go see the dock's height before the layout applied the last one
    grown = dock.property("grownHeights") or []
    if dock.height() < _rows_height(win) or any(abs(dock.height() - h) <= FOLLOW_SLACK for h in grown):
        height = _preferred(win)[1]
        win.resizeDocks([dock], [height], Qt.Vertical)
        dock.setProperty("grownHeights", [*grown[-5:], height] if _rows_height(win) else None)


def _docked(dock) -> bool:
    # isVisibleTo, not isVisible: at the first resize event the window is not shown yet
    return dock.isVisibleTo(dock.parentWidget()) and not dock.isFloating()


def default_docks(win) -> None:
    panel, timeline = _preferred(win)
    win.resizeDocks([win.panel_dock], [panel], Qt.Horizontal)
    win.resizeDocks([win.timeline_dock], [timeline], Qt.Vertical)


def squashed(win) -> bool:
    """A dock pressed to its minimum while the window has room for more."""
    panel, timeline = _preferred(win)
    narrow = _docked(win.panel_dock) and \
        win.panel_dock.width() <= win.panel_dock.minimumSizeHint().width() + 4 and panel > PANEL_MIN_WIDTH + 40
    low = _docked(win.timeline_dock) and \
        win.timeline_dock.height() <= win.timeline_dock.minimumSizeHint().height() + 4 and \
        timeline > TIMELINE_MIN_HEIGHT + 30
    view = win.centralWidget()
    cramped = view is not None and view.width() <= view.minimumSizeHint().width() + 4 and \
        win.panel_dock.width() > panel + 40
    return narrow or low or cramped


def cards_too_narrow(win) -> bool:
    """The candidate cards show the star alone although the default panel at this
    size would give them room for the word (a panel left narrow by a smaller window)."""
    words = win.panel.width_for_words()
    return _docked(win.panel_dock) and _preferred(win)[0] >= words and win.panel_dock.width() < words


def sane(win) -> bool:
    """The layout is usable at the window's current size (see the module's docstring)."""
    return not squashed(win) and not cards_too_narrow(win)


def following(win, old: QSize | None) -> bool:
    """The docks are where ``default_docks`` put them for the window's old size."""
    if old is None or not old.isValid() or old == win.size():
        return False
    panel, timeline = _preferred(win, old)
    return (not _docked(win.panel_dock) or abs(win.panel_dock.width() - panel) <= FOLLOW_SLACK) and \
        (not _docked(win.timeline_dock) or abs(win.timeline_dock.height() - timeline) <= FOLLOW_SLACK)


def relayout(win, old: QSize | None = None) -> None:
    """From the window's resize event (``old``: its size before)."""
    if following(win, old) or not sane(win):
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
    if win.width() < MIN_WIDTH or win.height() < MIN_HEIGHT or not sane(win):
        return  # keep the last good one
    settings.setValue("window/geometry", win.saveGeometry())
    settings.setValue("window/state", win.saveState(LAYOUT_VERSION))


def restore_layout(win, geometry, state) -> None:
    if isinstance(geometry, QByteArray):
        win.restoreGeometry(geometry)
        if win.width() < MIN_WIDTH or win.height() < MIN_HEIGHT:
            win.resize(max(win.width(), MIN_WIDTH), max(win.height(), MIN_HEIGHT))
    if isinstance(state, QByteArray):
        # another version is ignored and the defaults stay; one that is not sane for
        # the window's size is replaced by the defaults at the first resize event (at show)
        win.restoreState(state, LAYOUT_VERSION)
