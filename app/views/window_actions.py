"""The main window's actions, menus, toolbar and bar menu, each from one table.

``ACTIONS`` names every window action: the attribute it becomes on the window
(``act_new``; ``act_marks`` and ``act_picks`` are lists), its text as a
function (set again after a language switch), the window's slot it calls,
its shortcut and its toolbar icon. ``MENUS``, ``TOOLBAR`` and ``BAR_MENU``
list the window's attributes by name; ``"-"`` is a separator. In a menu, an
attribute holding a list adds every action in it, and one holding a ``QMenu``
adds it as a submenu. The View menu starts with the toggles of the window's
docks (``win.docks``), in the order the window added them.

``build(win)`` makes the actions, the menu bar and the toolbar;
``update_actions(win)`` enables them from the model's state (after every edit,
selection and undo); ``show_play_state(win, playing)`` turns Play into Pause.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, NamedTuple, Optional

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QActionGroup, QIcon, QKeySequence
from PySide6.QtWidgets import QMenu, QToolBar

from .. import i18n
from .. import settings as app_settings
from ..models.dancers import MAX_DANCERS
from . import group_menu, window_layout


def icon(name: str) -> QIcon:
    path = Path(__file__).resolve().parents[1] / "resources" / f"{name}.svg"
    return QIcon(str(path)) if path.exists() else QIcon()


class Act(NamedTuple):
    name: str  # the window attribute (a list for the numbered ones)
    text: Callable[[], str]
    slot: Callable  # slot(win)
    keys: object = None  # a QKeySequence, a StandardKey or a string
    icon: Optional[str] = None


def _candidate_keys() -> list[Act]:
    """Keys 1-6 mark candidate 1-6 good (or not); Alt+1-6 select it."""
    acts = []
    for i in range(6):
        acts.append(Act("act_marks", lambda i=i: i18n.tr("Mark Candidate {number} Good", number=i + 1),
                        lambda w, i=i: w.toggle_mark(i), str(i + 1)))
        acts.append(Act("act_picks", lambda i=i: i18n.tr("Select Candidate {number}", number=i + 1),
                        lambda w, i=i: w.pick(i), f"Alt+{i + 1}"))
    return acts


LISTS = ("act_marks", "act_picks")  # the actions kept in a list on the window

# In the window's order of actions (the Help dialog lists the shortcuts in it).
ACTIONS = [
    Act("act_new", lambda: i18n.tr("&New Project"), lambda w: w.document.new_project(), QKeySequence.New, "new"),
    Act("act_open", lambda: i18n.tr("&Open Project…"), lambda w: w.open_project_dialog(), QKeySequence.Open, "open"),
    Act("act_save", lambda: i18n.tr("&Save"), lambda w: w.document.save(), QKeySequence.Save, "save"),
    Act("act_save_as", lambda: i18n.tr("Save &As…"), lambda w: w.document.save_as(), QKeySequence.SaveAs),
    Act("act_open_song", lambda: i18n.tr("Open &Song…"), lambda w: w.open_song_dialog(), "Ctrl+Shift+O", "song"),
    Act("act_import", lambda: i18n.tr("&Import Motion Folder…"), lambda w: w.import_dialog(), "Ctrl+I", "import"),
    Act("act_import_files", lambda: i18n.tr("Import Motion &Files…"), lambda w: w.import_files_dialog()),
    Act("act_import_with_song", lambda: i18n.tr("Import Motion with Its So&ng…"), lambda w: w.import_with_song_dialog()),
    Act("act_export", lambda: i18n.tr("&Export…"), lambda w: w.export_dialog(), "Ctrl+E", "export"),
    Act("act_quit", lambda: i18n.tr("&Quit"), lambda w: w.close(), QKeySequence.Quit),
    Act("act_clear", lambda: i18n.tr("&Clear Bar"), lambda w: w.document.clear(), QKeySequence.Delete),
    # one toggle: checked while the selected bars are locked; Ctrl+L locks, Ctrl+Shift+L unlocks
    Act("act_lock", lambda: i18n.tr("&Lock Bar"), lambda w: w.lock_toggled(), "Ctrl+L", "lock"),
    Act("act_unlock", lambda: i18n.tr("U&nlock Bar"), lambda w: w.document.lock(False), "Ctrl+Shift+L", "unlock"),
    Act("act_grid", lambda: i18n.tr("&Beat Grid…"), lambda w: w.beat_grid_dialog(), "Ctrl+B"),
    Act("act_settings", lambda: i18n.tr("Project &Settings…"), lambda w: w.settings_dialog()),
    Act("act_add_dancer", lambda: i18n.tr("&Add Dancer"), lambda w: w.document.dancers.add()),
    Act("act_remove_dancer", lambda: i18n.tr("&Remove Dancer"), lambda w: w.document.dancers.remove()),
    Act("act_rename_dancer", lambda: i18n.tr("Re&name Dancer…"), lambda w: w.rename_dancer_dialog()),
    Act("act_dancer_up", lambda: i18n.tr("Move Dancer &Up"),
        lambda w: w.document.dancers.move(w.model.current_dancer, w.model.current_dancer - 1)),
    Act("act_dancer_down", lambda: i18n.tr("Move Dancer &Down"),
        lambda w: w.document.dancers.move(w.model.current_dancer, w.model.current_dancer + 1)),
    Act("act_group_move", lambda: i18n.tr("Set &Group Move from Routine"),
        lambda w: w.document.group_moves.set_from_routine()),
    Act("act_play", lambda: i18n.tr("&Play / Pause"), lambda w: w.toggle_play(), Qt.Key_Space, "play"),
    Act("act_play_bar", lambda: i18n.tr("Play Selected &Bars in a Loop"), lambda w: w.toggle_play_bars(),
        "Shift+Space", "play"),
    *_candidate_keys(),
    # More like this from the timeline (the selected bar's move) and the viewport
    # (the move at the play head); the candidate panel has its own ≈ buttons.
    Act("act_more_like", lambda: i18n.tr("&More Like This Bar's Move"), lambda w: w.more_like_bar(), "Ctrl+M"),
    Act("act_more_like_here", lambda: i18n.tr("More Like the Move &Playing Now"), lambda w: w.more_like_playing()),
    Act("act_search", lambda: i18n.tr("&Search"), lambda w: w.search(), "Ctrl+F", "search"),
    Act("act_different", lambda: i18n.tr("Something &Different"), lambda w: w.something_different(), "Ctrl+D"),
    Act("act_set", lambda: i18n.tr("S&et"), lambda w: w.document.set_candidate(), "Ctrl+Return", "set"),
    Act("act_generate", lambda: i18n.tr("&Generate"), lambda w: w.document.generate(), "Ctrl+G", "generate"),
    Act("act_cancel", lambda: i18n.tr("Cancel Job"), lambda w: w.jobs.cancel_all(), Qt.Key_Escape),
    Act("act_in_place", lambda: i18n.tr("Candidates Dance in &Place"),
        lambda w: w.set_previews_in_place(w.act_in_place.isChecked())),
    Act("act_dancer_names", lambda: i18n.tr("Dancer &Names in the Viewport"),
        lambda w: w.set_dancer_names(w.act_dancer_names.isChecked())),
    Act("act_help", lambda: i18n.tr("&Getting Started"), lambda w: w.show_help("workflow"), QKeySequence.HelpContents),
    Act("act_help_keys", lambda: i18n.tr("&Keyboard Shortcuts"), lambda w: w.show_help("shortcuts")),
    Act("act_help_data", lambda: i18n.tr("&Where Your Data Lives"), lambda w: w.show_help("data")),
]

SUBMENUS = [  # (window attribute, title): filled below or by the window
    ("recent_menu", lambda: i18n.tr("Recent &Projects")),
    ("grid_edits_menu", lambda: i18n.tr("Beat Grid &Edits")),
    ("candidates_menu", lambda: i18n.tr("&Candidates")),
    ("language_menu", lambda: i18n.tr("&Language")),
    ("dancers_menu", lambda: i18n.tr("&Dancers")),
]

MENUS = [
    ("file_menu", lambda: i18n.tr("&File"), ["act_new", "act_open", "act_save", "act_save_as", "recent_menu", "-",
                                             "act_open_song", "act_import", "act_import_files", "act_import_with_song",
                                             "act_export", "-",
                                             "act_quit"]),
    ("edit_menu", lambda: i18n.tr("&Edit"), ["act_undo", "act_redo", "-", "act_clear", "act_lock", "act_unlock", "-",
                                             "act_grid", "grid_edits_menu", "act_settings", "-", "dancers_menu",
                                             "group_menu", "act_group_move"]),
    ("play_menu", lambda: i18n.tr("&Play"), ["act_play", "act_play_bar", "act_search", "act_different", "act_more_like", "act_set",
                                             "act_generate", "candidates_menu"]),
    ("view_menu", lambda: i18n.tr("&View"), ["dock_toggles", "act_in_place", "act_dancer_names", "language_menu",
                                             "toolbar_toggle"]),
    ("help_menu", lambda: i18n.tr("&Help"), ["act_help", "act_help_keys", "act_help_data"]),
]

TOOLBAR = ["act_open_song", "act_import", "-", "act_undo", "act_redo", "-", "act_play", "act_play_bar", "act_search",
           "act_set", "act_lock", "act_generate", "-", "act_export"]

BAR_MENU = ["act_play_bar", "act_more_like", "-", "act_lock", "act_unlock", "act_clear", "-", "act_grid", "-",
            "dancers_menu", "group_menu"]
DANCERS_MENU = ["act_add_dancer", "act_remove_dancer", "act_rename_dancer", "-", "act_dancer_up", "act_dancer_down"]


def build(win) -> None:
    """The window's actions, menus and toolbar (``win.texts`` keeps their words)."""
    for name in LISTS:
        setattr(win, name, [])
    for a in ACTIONS:
        action = _action(win, a)
        if a.name in LISTS:
            getattr(win, a.name).append(action)
        else:
            setattr(win, a.name, action)
    win.act_lock.setCheckable(True)
    win.act_in_place.setCheckable(True)
    win.act_dancer_names.setCheckable(True)
    win.act_play.setShortcutContext(Qt.WindowShortcut)
    win.texts.add(win.act_play_bar.setIconText, lambda: i18n.tr("Loop Bar"))
    _undo_actions(win)
    _toolbar(win)
    _menus(win)


def _action(win, a: Act) -> QAction:
    action = QAction(win)
    win.texts.add(action.setText, a.text)
    # a toolbar button shows the words alone: Qt drops "&", not a Japanese-style "(&S)"
    win.texts.add(action.setIconText, lambda: i18n.without_mnemonic(a.text()))
    if a.keys is not None:
        action.setShortcut(QKeySequence(a.keys))
    if a.icon:
        action.setIcon(icon(a.icon))
    action.triggered.connect(lambda checked=False: a.slot(win))
    win.addAction(action)
    return action


def _undo_actions(win) -> None:
    stack = win.undo_stack
    win.act_undo = stack.createUndoAction(win)
    win.act_undo.setShortcuts(QKeySequence.Undo)
    win.act_undo.setIcon(icon("undo"))
    win.act_redo = stack.createRedoAction(win)
    win.act_redo.setShortcuts(QKeySequence.Redo)
    win.act_redo.setIcon(icon("redo"))
    # the toolbar says just Undo/Redo; the menu and the tooltip name the edit
    win.texts.add(win.act_undo.setIconText, lambda: i18n.tr("Undo"))
    win.texts.add(win.act_redo.setIconText, lambda: i18n.tr("Redo"))

    # the stack's own actions say "prefix text"; ours are translated, and set after it
    _name_the_edit(win, win.act_undo, stack.undoTextChanged, stack.undoText, lambda t: (
        (i18n.tr("&Undo {action}", action=t), i18n.tr("Undo {action}", action=t)) if t
        else (i18n.tr("&Undo"), i18n.tr("Undo"))))
    _name_the_edit(win, win.act_redo, stack.redoTextChanged, stack.redoText, lambda t: (
        (i18n.tr("&Redo {action}", action=t), i18n.tr("Redo {action}", action=t)) if t
        else (i18n.tr("&Redo"), i18n.tr("Redo"))))


def _name_the_edit(win, action: QAction, changed, current: Callable[[], str], words) -> None:
    """``action``'s text and tooltip, ``words(edit)``, follow the stack's next edit."""
    def show(text):
        try:
            menu_text, tip = words(text)
            action.setText(menu_text)
            action.setToolTip(tip)
        except RuntimeError:  # the stack outlives its actions while the window is destroyed
            pass

    changed.connect(show)
    win.texts.add(lambda: show(current()))


def _toolbar(win) -> None:
    tb = QToolBar(win)
    win.texts.add(tb.setWindowTitle, lambda: i18n.tr("Main"))
    tb.setObjectName("mainToolBar")
    tb.setToolButtonStyle(Qt.ToolButtonTextBesideIcon)
    _fill(tb, win, TOOLBAR)
    win.addToolBar(tb)
    win.main_toolbar = tb
    win.toolbar_toggle = tb.toggleViewAction()


def _menus(win) -> None:
    for name, title in SUBMENUS:
        menu = QMenu(win)
        win.texts.add(menu.setTitle, title)
        setattr(win, name, menu)
    win.grid_edits_menu.addActions(win.beat_grid_editor.actions)
    win.candidates_menu.addActions(win.act_marks + win.act_picks)
    _fill(win.dancers_menu, win, DANCERS_MENU)
    group_menu.build(win)  # Edit ▸ Group: formations, modes, contacts (its own table)
    _language_menu(win)
    win.dock_toggles = [d.toggleViewAction() for d in win.docks]
    bar = win.menuBar()
    for name, title, items in MENUS:
        menu = bar.addMenu("")
        win.texts.add(menu.setTitle, title)
        _fill(menu, win, items)
        setattr(win, name, menu)
    # Play's label changes with the state; its button keeps the width of the longest, so nothing shifts
    win.texts.add(lambda: steady_play_width(win))


def _fill(widget, win, names) -> None:
    for name in names:
        item = None if name == "-" else getattr(win, name)
        if item is None:
            widget.addSeparator()
        elif isinstance(item, QMenu):
            widget.addMenu(item)
        elif isinstance(item, list):
            widget.addActions(item)
        else:
            widget.addAction(item)


def _language_menu(win) -> None:
    """View ▸ Language: English / 日本語, each named in its own language; applied at once and saved."""
    group = QActionGroup(win)
    win.language_actions = {}
    for code, name in i18n.LANGUAGES.items():
        a = win.language_menu.addAction(name)
        a.setCheckable(True)
        a.setChecked(code == i18n.current_language())
        a.setObjectName(f"language_{code}")
        group.addAction(a)
        a.triggered.connect(lambda checked=False, code=code: win.set_language(code))
        win.language_actions[code] = a


def bar_menu(win) -> QMenu:
    """What a right-click on the timeline offers for the selected bars."""
    menu = QMenu(win)
    _fill(menu, win, BAR_MENU)
    return menu


def fill_recent(menu: QMenu, document) -> None:
    """File ▸ Recent Projects, read from the settings as the menu opens."""
    menu.clear()
    items = app_settings.recent_projects()
    if not items:
        a = menu.addAction(i18n.tr("(none)"))
        a.setEnabled(False)
    for p in items:
        a = menu.addAction(p)
        a.triggered.connect(lambda checked=False, p=p: document.confirm_discard() and document.open_project(p))


def update_actions(win) -> None:
    """Each action enabled when it can do something (Lock also says Lock or Unlock)."""
    m = win.model
    has_sel = m.selection() is not None
    bars = m.selected_bars()
    win.act_search.setEnabled(m.ready and has_sel)
    win.act_different.setEnabled(m.ready and m.selected_bar is not None)
    win.act_more_like.setEnabled(m.ready and m.selected_bar is not None
                                 and m.danced_move(m.selected_bar) is not None)
    win.act_more_like_here.setEnabled(m.ready and m.dance is not None)
    win.act_set.setEnabled(win.panel.can_set())  # the panel's Set says the same
    win.act_generate.setEnabled(m.ready)
    win.act_export.setEnabled(m.dance is not None)
    win.act_play.setEnabled(m.song is not None)
    win.act_play_bar.setEnabled(m.song is not None and has_sel)
    win.act_clear.setEnabled(any(m.bar(b).segment is not None for b in bars))
    with_move = [b for b in bars if m.bar(b).segment is not None]
    locked = bool(with_move) and all(m.bar(b).locked for b in with_move)
    win.act_lock.setEnabled(bool(with_move))
    win.act_lock.setChecked(locked)
    # The menu keeps "Lock Bar" with its check mark (Edit ▸ Unlock Bar is the other entry); the
    # toolbar's button, which shows no check mark, says what pressing it does.
    _set_words(win.act_lock, i18n.tr("&Lock Bar"), i18n.tr("Unlock Bar") if locked else i18n.tr("Lock Bar"),
               "unlock" if locked else "lock")
    win.act_unlock.setEnabled(any(m.bar(b).locked for b in bars))
    win.act_grid.setEnabled(m.song is not None)
    n, cur = m.n_dancers, m.current_dancer
    win.act_add_dancer.setEnabled(n < MAX_DANCERS)
    win.act_remove_dancer.setEnabled(n > 1)
    win.act_dancer_up.setEnabled(cur > 0)
    win.act_dancer_down.setEnabled(cur < n - 1)
    group_menu.update(win)
    win.act_group_move.setEnabled(win.document.group_moves.can_set())


def _set_words(action: QAction, text: str, button: str, icon_name: str) -> None:
    if action.text() == text and action.iconText() == button and action.property("furitsukeIcon") == icon_name:
        return  # every selection asks (Lock's words): an SVG icon read again costs ~5 ms
    action.setText(text)
    action.setIconText(button)
    action.setIcon(icon(icon_name))
    action.setProperty("furitsukeIcon", icon_name)


def show_play_state(win, playing: bool) -> None:
    words = i18n.tr("&Pause") if playing else i18n.tr("&Play")
    _set_words(win.act_play, words, i18n.without_mnemonic(words), "pause" if playing else "play")


def steady_play_width(win) -> None:
    """Play's words in the current language, the button as wide as the longest."""
    win.play_texts = (i18n.tr("&Play"), i18n.tr("&Pause"))
    win.act_play.setIconText("")  # measured from the words the button will show
    window_layout.steady_width(win.main_toolbar, win.act_play,
                               tuple(i18n.without_mnemonic(t) for t in win.play_texts))
    show_play_state(win, win.playback.is_playing())
