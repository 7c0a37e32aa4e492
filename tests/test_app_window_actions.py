"""The window's actions, menus and toolbar come from tables (app/views/window_actions.py):
what the tables promise, checked on a real window."""
from __future__ import annotations

from test_app_support import close_window, home  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QKeySequence  # noqa: E402
from PySide6.QtWidgets import QLabel  # noqa: E402

from app.views import window_actions  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402


def _menu_actions(menu) -> list:
    out = []
    for a in menu.actions():
        out.append(a)
        if a.menu() is not None:
            out += _menu_actions(a.menu())
    return out


def test_every_table_action_is_reachable_and_no_two_share_a_key(qtbot, home):
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    try:
        in_menus = {id(a) for m in win.menuBar().actions() for a in _menu_actions(m.menu())}
        names = {a.name for a in window_actions.ACTIONS}
        for name in names:
            actions = getattr(win, name)
            for a in actions if isinstance(actions, list) else [actions]:
                # a menu shows it, or (Cancel Job: Esc; the viewport's More Like) the window's keys do
                assert id(a) in in_menus or a in win.actions(), name
        keys = {}
        for a in [win.act_undo, win.act_redo] + win.actions():
            for k in a.shortcuts():
                text = k.toString(QKeySequence.PortableText)
                assert text not in keys, f"{text} is both {keys[text]!r} and {a.text()!r}"
                keys[text] = a.text()
        assert len(keys) > 30
    finally:
        close_window(win)


class WithOneMore(MainWindow):
    """The window with one more dock, added by one ``add_dock`` line after the candidates'."""

    def add_dock(self, widget, title, name, area):
        dock = super().add_dock(widget, title, name, area)
        if name == "candidatesDock":
            self.extra_dock = super().add_dock(QLabel("extra"), lambda: "Extra", "extraDock",
                                               Qt.RightDockWidgetArea)
        return dock


def test_each_dock_added_in_the_window_gets_its_view_menu_toggle(qtbot, home):
    """Adding a panel is one ``add_dock`` line: its toggle comes into View by itself, in order."""
    win = WithOneMore(interactive=False)
    qtbot.addWidget(win)
    try:
        assert win.docks == [win.panel_dock, win.extra_dock, win.timeline_dock, win.library_dock, win.move_map_dock,
                             win.stage_dock]
        view = win.view_menu.actions()
        assert view[:len(win.docks)] == [d.toggleViewAction() for d in win.docks]
        assert [a.text() for a in view[:5]] == ["Candidates", "Extra", "Timeline", "Library", "Move Map"]
    finally:
        close_window(win)


def test_file_dialogs_open_where_that_kind_of_file_was_last_found(qtbot, home, tmp_path, monkeypatch):
    """Every file dialog opened in the folder the program was started from (issue 27 item 13). Now each kind
    opens where its last file was found, else in the project's folder, else the home folder."""
    import os
    from pathlib import Path

    from app.views import main_window as mw

    asked = []

    def open_name(parent, title, start, filt):
        asked.append(("file", start))
        return answers.pop(0), ""

    def open_names(parent, title, start, filt):
        asked.append(("files", start))
        return [answers.pop(0)], ""

    def folder(parent, title, start):
        asked.append(("folder", start))
        return answers.pop(0)

    monkeypatch.setattr(mw.QFileDialog, "getOpenFileName", open_name)
    monkeypatch.setattr(mw.QFileDialog, "getOpenFileNames", open_names)
    monkeypatch.setattr(mw.QFileDialog, "getExistingDirectory", folder)
    songs, moves, elsewhere = tmp_path / "songs", tmp_path / "moves" / "salsa", tmp_path / "launched_here"
    for d in (songs, moves, elsewhere):
        d.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    try:
        opened = []
        monkeypatch.setattr(win.document, "open_song", lambda p: opened.append(p))
        monkeypatch.setattr(win.document, "import_bvh", lambda paths, **kw: opened.append(paths))
        monkeypatch.setattr(win.document, "confirm_discard", lambda: True)
        answers = [str(songs / "a.ogg"), str(moves), str(moves / "x.bvh")]
        win.open_song_dialog()  # nothing remembered, no project: the home folder, not where it was started
        win.import_dialog()
        win.import_files_dialog()  # the folder holding the last folder imported
        answers = [str(songs / "b.ogg")]
        win.open_song_dialog()  # where the last song was found
        assert asked == [("file", str(Path.home())), ("folder", str(Path.home())), ("files", str(moves.parent)),
                         ("file", str(songs))], asked
        assert os.getcwd() == str(elsewhere) and all(start != str(elsewhere) for _, start in asked)
    finally:
        close_window(win)
