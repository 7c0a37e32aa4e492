"""Edit ▸ Group (also in the timeline's bar menu): formations, travel, hold on spot, modes, contacts.

Every entry calls the document's group edits (``DocumentController.group``), one undoable
command each:

- *Formation* ▸ Line, V, Diagonal, Circle, Two Rows: the keyframe on the selected bar (or
  the bar at the play head) set to the preset; *Remove Formation Keyframe*;
- *Travel Into the Keyframe* ▸ over the bar before it (the default), or 1, 2, 4, 8 or 16
  counts: checked as the keyframe says;
- *Hold Dancers on Their Spots*: checked as the group says;
- *Mode on the Selected Bars* ▸ Each Their Own, Unison, Mirror, Canon by 1, 2 or 4 counts:
  for every dancer, led by the current one (mirror: every other dancer from the leader), and
  *Mirror These Dancers* ▸ each other dancer, checkable (a mirror of the chosen ones);
- *Allow Contact* ▸ one checkable entry per pair of dancers (filled as it opens).

``build(win)`` makes the menu (``win.group_menu``) before the menu bar is filled;
``update(win)`` enables and checks its entries from the model (with the window's others).
"""
from __future__ import annotations

from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import QMenu

from .. import i18n
from ..wording import mode_name, preset_label
from .stage_view import PRESETS

TRAVEL_COUNTS = (None, 1, 2, 4, 8, 16)  # None: the bar before the keyframe
MODES = (("own", 1), ("unison", 1), ("mirror", 1), ("canon", 1), ("canon", 2), ("canon", 4))


def _travel_words(counts) -> str:
    if counts is None:
        return i18n.tr("Over the Bar Before It")
    return i18n.tr("Over %n counts", None, int(counts))


def _action(win, menu: QMenu, text, slot, checkable: bool = False) -> QAction:
    a = QAction(win)
    win.texts.add(a.setText, text)
    a.setCheckable(checkable)
    a.triggered.connect(lambda checked=False: slot(checked))
    menu.addAction(a)
    return a


def _submenu(win, parent: QMenu, title) -> QMenu:
    menu = QMenu(win)
    win.texts.add(menu.setTitle, title)
    parent.addMenu(menu)
    return menu


def build(win) -> QMenu:
    edits = win.document.group
    menu = QMenu(win)
    win.texts.add(menu.setTitle, lambda: i18n.tr("&Group"))
    menu.setObjectName("groupMenu")
    forms = _submenu(win, menu, lambda: i18n.tr("&Formation"))
    win.act_presets = [_action(win, forms, lambda n=name: preset_label(n), lambda _c, n=name: edits.preset(n))
                       for name in PRESETS]
    win.act_remove_keyframe = _action(win, menu, lambda: i18n.tr("&Remove Formation Keyframe"),
                                      lambda _c: edits.remove_keyframe())
    travel = _submenu(win, menu, lambda: i18n.tr("&Travel Into the Keyframe"))
    exclusive = QActionGroup(win)
    exclusive.setExclusionPolicy(QActionGroup.ExclusionPolicy.ExclusiveOptional)  # odd counts: none checked
    win.act_travel = []
    for counts in TRAVEL_COUNTS:
        a = _action(win, travel, lambda c=counts: _travel_words(c), lambda _c, c=counts: edits.set_travel_counts(c),
                    checkable=True)
        exclusive.addAction(a)
        win.act_travel.append(a)
    win.act_hold_on_spot = _action(win, menu, lambda: i18n.tr("&Hold Dancers on Their Spots"),
                                   lambda on: edits.set_hold_on_spot(on), checkable=True)
    menu.addSeparator()
    modes = _submenu(win, menu, lambda: i18n.tr("&Mode on the Selected Bars"))
    win.act_modes = [_action(win, modes, lambda m=mode, k=k: mode_name(m, k),
                             lambda _c, m=mode, k=k: edits.set_mode(m, k)) for mode, k in MODES]
    modes.addSeparator()
    win.mirrored_menu = _submenu(win, modes, lambda: i18n.tr("Mirror &These Dancers"))
    win.mirrored_menu.aboutToShow.connect(lambda: fill_mirrored(win))
    win.contacts_menu = _submenu(win, menu, lambda: i18n.tr("Allow &Contact"))
    win.contacts_menu.aboutToShow.connect(lambda: fill_contacts(win))
    menu.aboutToShow.connect(lambda: update(win))  # the play head may have moved the target bar
    win.group_menu = menu
    return menu


def fill_mirrored(win) -> None:
    """Mode ▸ Mirror These Dancers ▸ each dancer but the current one (the leader), checked when
    mirrored on the selected bars: a mirror of the chosen ones instead of every other."""
    menu, m, edits = win.mirrored_menu, win.model, win.document.group
    menu.clear()
    chosen = edits.mirrored()
    for i, name in enumerate(m.dancer_names()):
        if i == m.current_dancer:
            continue
        act = menu.addAction(name)
        act.setCheckable(True)
        act.setChecked(i in chosen)
        act.triggered.connect(lambda on, i=i: edits.set_mirrored(i, bool(on)))


def fill_contacts(win) -> None:
    """Allow Contact ▸ one entry per pair of dancers, checked when they may touch."""
    menu, m, edits = win.contacts_menu, win.model, win.document.group
    menu.clear()
    names = m.dancer_names()
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            act = menu.addAction(i18n.tr("{a} and {b}", a=names[a], b=names[b]))
            act.setCheckable(True)
            act.setChecked(edits.contact_allowed(a, b))
            act.triggered.connect(lambda on, a=a, b=b: edits.set_contact(a, b, bool(on)))
    if len(names) < 2:
        act = menu.addAction(i18n.tr("(add a dancer first)"))
        act.setEnabled(False)


def update(win) -> None:
    """Each entry enabled when it can do something, checked as the document says."""
    m, edits = win.model, win.document.group
    bar = edits.target_bar()
    keyframe = edits.keyframe(bar) if bar is not None else None
    for a in win.act_presets:
        a.setEnabled(bar is not None)
    win.act_remove_keyframe.setEnabled(keyframe is not None)
    counts = keyframe.get("travel_counts") if keyframe is not None else ...
    for a, c in zip(win.act_travel, TRAVEL_COUNTS):
        a.setEnabled(keyframe is not None)
        a.setChecked(keyframe is not None and c == counts)
    win.act_hold_on_spot.setChecked(bool(m.group.get("hold_on_spot")))
    win.act_hold_on_spot.setEnabled(m.n_dancers > 1 or bool(m.group.get("hold_on_spot")))
    for a in win.act_modes:
        a.setEnabled(m.n_dancers > 1 and bool(m.selected_bars()))
    win.mirrored_menu.setEnabled(m.n_dancers > 1 and bool(m.selected_bars()))
    win.contacts_menu.setEnabled(m.n_dancers > 1)
