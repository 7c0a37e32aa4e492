"""A live language switch (View ▸ Language) leaves nothing in the other language
(issue 27 items 9 and 10): the walk of tests/language_walk.py over the window,
its menus and submenus, the bar menu, its dialogs, the undo entries and the
status bar, after a switch to Japanese and back; and the Help dialog's
headings, shortcut list and title.

Run under xvfb-run like the other editor tests.
"""
from __future__ import annotations

import pytest
from shiboken6 import Shiboken

from test_app_support import close_window, home, shown_window  # noqa: F401  (sets QT_QPA_PLATFORM; a fresh $FURITSUKE_HOME)

from PySide6.QtWidgets import QApplication, QComboBox  # noqa: E402

from app import i18n  # noqa: E402
from app import settings as app_settings  # noqa: E402
from app.views.dialogs import BeatGridDialog, SettingsDialog  # noqa: E402
from app.views.export_dialog import ExportDialog  # noqa: E402
from app.views.main_window import MainWindow  # noqa: E402
from language_walk import english_left, japanese_left, visible_texts  # noqa: E402

NAMED_IN_ITS_OWN_LANGUAGE = {"日本語"}  # View ▸ Language names each language in its own


@pytest.fixture
def window(qtbot, home):
    i18n.install(QApplication.instance(), "en")
    win = shown_window(qtbot)
    yield win
    close_window(win)
    i18n.install(QApplication.instance(), "en")


def _edit_a_little(win):
    """The demo with a few edits on the undo stack (a mark, a Search, a Set on one bar and on
    two, an unlock, two grid edits), the last one undone."""
    win.document.load_demo()
    assert win.wait_idle(300) and win.model.ready, win.errors
    m = win.model
    m.set_selection(1)
    assert win.wait_idle(60)
    page = m.searches.page(1)
    win.document.mark(page[1], True)
    win.search()
    assert win.wait_idle(120)
    m.set_selected_candidate(m.searches.page(1)[0])
    win.document.set_candidate()
    win.document.lock(False)
    m.set_selection(3, 4)
    assert win.wait_idle(60)
    m.set_selected_candidate(m.searches.page(3)[0])
    win.document.set_candidate()  # two bars, one entry
    win.beat_grid_editor.scale(2.0)  # twice the bars (the dance follows them)
    win.beat_grid_editor.scale(0.5)
    assert win.undo_stack.count() >= 7
    win.undo_stack.undo()  # a redo entry too
    win.model.set_dance(None)  # no dance: the viewport says Press Generate, and that is walked too
    assert win.viewport.label() == "Press Generate to see the whole dance"
    _say_where_and_what(win)
    assert win.time_label.text().endswith("bar 2"), win.time_label.text()


def _say_where_and_what(win):
    """The status bar names the play head's bar (bar 2) and says a passing message."""
    win.seek(float(win.model.bar_time(1)[0]) + 0.1)
    win.statusBar().showMessage(i18n.tr("Nothing to export yet: press Generate first."))


def _lasting_dialogs(win):
    """The window's dialogs that stay open across a switch: Help and the import's panel."""
    win.show_help("shortcuts")
    win.show_import_result(*_empty_import())


def _modal_dialogs(win):
    """The modal dialogs, made as they open now (none is open while the language menu
    is used); close them with ``_close`` before the next switch."""
    m = win.model
    return [ExportDialog(app_settings.settings(), win.export_suggestion(), win),
            BeatGridDialog(m.grid_origin(), None, float(m.song.bar_beats[0, 0]), None, float(m.song.duration), win),
            SettingsDialog(m.settings, win)]


def _close(dialogs):
    for d in dialogs:
        Shiboken.delete(d)


def _empty_import():
    from engine.library.importing import ImportReport

    return ImportReport(), ["/nowhere"]


def _report(found) -> str:
    """Each text once, with the first place it was seen."""
    first = {}
    for where, text in found:
        first.setdefault(text, where)
    return "\n".join(f"  {where}: {text!r}" for text, where in first.items())


def test_a_switch_each_way_leaves_no_text_of_the_other_language(qtbot, window):
    win = window
    _edit_a_little(win)
    _lasting_dialogs(win)
    dialogs = _modal_dialogs(win)
    english = visible_texts(win)
    assert len(english) > 300 and any(w.startswith("undo entry") for w, _ in english)
    assert not win.timeline.plot.getViewBox().menuEnabled()  # pyqtgraph's own menu, which the walk skips
    assert not japanese_left(english, NAMED_IN_ITS_OWN_LANGUAGE), _report(japanese_left(english, NAMED_IN_ITS_OWN_LANGUAGE))
    _close(dialogs)

    win.set_language("ja")
    qtbot.wait(10)  # the import panel said again: the old one is gone
    dialogs = _modal_dialogs(win)
    english_after = english_left(visible_texts(win))
    japanese_bits = ["小節" in win.time_label.text(), win.act_undo.text().startswith("元に戻す"),
                     _focus_fits(win.panel.focus)]
    _close(dialogs)
    _say_where_and_what(win)  # the status bar said in Japanese, then switched back

    win.set_language("en")
    qtbot.wait(10)
    dialogs = _modal_dialogs(win)
    japanese_after = japanese_left(visible_texts(win), NAMED_IN_ITS_OWN_LANGUAGE)
    english_bits = [win.time_label.text().endswith("bar 2"), win.act_redo.text() == "&Redo Halve tempo",
                    _focus_fits(win.panel.focus)]
    _close(dialogs)
    assert english_after == [] and japanese_after == [], (
        "still in English after the switch to Japanese:\n" + _report(english_after)
        + "\nstill in Japanese after the switch back to English:\n" + _report(japanese_after))
    # the status bar's bar, the Undo action, and the Focus box wide enough for its words
    assert japanese_bits == [True] * 3 and english_bits == [True] * 3, (japanese_bits, english_bits)


def test_the_focus_box_grows_to_its_english_words_after_a_japanese_start(qtbot, home):
    """Started in Japanese, then switched to English: "quick (recommended)" is not cut."""
    i18n.install(QApplication.instance(), "ja")
    win = MainWindow(interactive=False)
    qtbot.addWidget(win)
    try:
        win.show()
        qtbot.waitExposed(win)
        assert _focus_fits(win.panel.focus)
        win.set_language("en")
        assert win.panel.focus.currentText() == "quick (recommended)"
        assert _focus_fits(win.panel.focus), (win.panel.focus.width(), win.panel.focus.currentText())
    finally:
        close_window(win)
        i18n.install(QApplication.instance(), "en")


def _focus_fits(box) -> bool:
    """The combo box is as wide as a new box holding the same words asks to be
    (Qt's default sizes a box once, at its first show, and never again)."""
    QApplication.processEvents()
    fresh = QComboBox()
    fresh.setFont(box.font())
    fresh.addItems([box.itemText(i) for i in range(box.count())])
    need = fresh.sizeHint().width()
    fresh.deleteLater()
    return box.width() >= need


def shown_title(widget) -> str:
    """A window's title as the platform shows it: Qt adds " — <application display name>"
    unless the title already ends with it (QPlatformWindow::formatWindowTitle)."""
    title, name = widget.windowTitle().replace("[*]", ""), QApplication.applicationDisplayName()
    return title if not name or title.endswith(name) else f"{title} — {name}"


@pytest.mark.parametrize("language", ["en", "ja"])
def test_help_says_its_headings_title_and_shortcuts_in_the_language(qtbot, window, language):
    win = window
    QApplication.setApplicationDisplayName("Furitsuke")  # as app.main sets it
    win.set_language(language)
    dlg = win.show_help("shortcuts")
    pages = {k: p.toPlainText() for k, p in dlg.pages.items()}
    headings = {"en": ["Making a dance in five steps", "Keyboard shortcuts", "Where your data lives"],
                "ja": ["ダンスを作る 5 つのステップ", "キーボードショートカット", "データの保存場所"]}[language]
    for key, heading in zip(("workflow", "shortcuts", "data"), headings):
        assert pages[key].splitlines()[0] == heading
    assert shown_title(dlg) == {"en": "Help — Furitsuke", "ja": "ヘルプ — Furitsuke"}[language]
    assert shown_title(win).count("Furitsuke") == 1
    lines = pages["shortcuts"].splitlines()  # a row's cells are lines: the action, then its key
    keys = dict(zip(lines[1::2], lines[2::2]))
    assert keys[i18n.tr("Undo")] == "Ctrl+Z" and keys[i18n.tr("Redo")] == "Ctrl+Shift+Z", keys
    assert keys[i18n.without_mnemonic(i18n.tr("Open &Song…"))] == "Ctrl+Shift+O"
    assert "F14" not in pages["shortcuts"] and all(k.isascii() for k in list(keys.values())[:-4]), keys


def test_help_left_open_follows_a_switch(qtbot, window):
    win = window
    dlg = win.show_help("workflow")
    win.set_language("ja")
    assert dlg.pages["workflow"].toPlainText().splitlines()[0] == "ダンスを作る 5 つのステップ"
    assert dlg.tabs.tabText(1) == i18n.tr("Shortcuts") != "Shortcuts"
    win.set_language("en")
    assert dlg.windowTitle() == "Help" and dlg.tabs.tabText(1) == "Shortcuts"
