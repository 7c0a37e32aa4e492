"""Every text a window shows, and which of them are in the wrong language
(tests/test_i18n_live.py; issue 27 items 9 and 10).

``visible_texts(win)`` walks the window and what it owns: every widget's words
(labels, buttons, combo-box items, tab and header titles, tooltips, window
titles, a text browser's lines), every action and menu (submenus, the bar
menu), the undo stack's entries, the status bar and the viewport's painted label. Each text comes with
where it was found, so a failure names the widget.

``english_left(texts)``: the texts that are still an English source of the
Japanese catalogue (``furitsuke_ja.ts``, or an engine message the editor
translates) with a different Japanese translation. ``japanese_left(texts)``:
texts holding kana or kanji.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from functools import lru_cache

from PySide6.QtGui import QAction
from PySide6.QtWidgets import (
    QAbstractButton,
    QAbstractItemView,
    QApplication,
    QComboBox,
    QGroupBox,
    QLabel,
    QLineEdit,
    QMenu,
    QTabWidget,
    QTextBrowser,
    QWidget,
)

from app import i18n

JAPANESE = re.compile(r"[\u3040-\u30ff\u3400-\u4dbf\u4e00-\u9fff\uff66-\uff9f]")
WORD = re.compile(r"[A-Za-z]{3,}")


def _lines(where: str, text) -> list[tuple[str, str]]:
    return [(where, line.strip()) for line in str(text or "").splitlines() if line.strip()]


def _owned_by(w: QWidget, win: QWidget) -> bool:
    while w is not None:
        if w is win:
            return True
        w = w.parentWidget()
    return False


def _widget_texts(w: QWidget) -> list[tuple[str, str]]:
    name = f"{type(w).__name__}({w.objectName() or '?'})"
    out = _lines(name + ".toolTip", w.toolTip()) + _lines(name + ".windowTitle", w.windowTitle() if w.isWindow()
                                                          else "")
    if isinstance(w, (QLabel, QAbstractButton)):
        out += _lines(name + ".text", w.text())
    if isinstance(w, QComboBox):
        out += [(f"{name}.item{i}", w.itemText(i)) for i in range(w.count())]
    if isinstance(w, QLineEdit):  # its text is the user's (a file name); the hint is ours
        out += _lines(name + ".placeholder", w.placeholderText())
    if isinstance(w, QGroupBox):
        out += _lines(name + ".title", w.title())
    if isinstance(w, QTabWidget):
        out += [(f"{name}.tab{i}", w.tabText(i)) for i in range(w.count())]
    if isinstance(w, QTextBrowser):
        out += _lines(name + ".page", w.toPlainText())
    if isinstance(w, QAbstractItemView) and w.model() is not None:
        from PySide6.QtCore import Qt

        m = w.model()
        out += [(f"{name}.header{c}", m.headerData(c, Qt.Horizontal)) for c in range(m.columnCount())
                if isinstance(m.headerData(c, Qt.Horizontal), str)]
    return out


def _action_texts(a: QAction, where: str) -> list[tuple[str, str]]:
    if a.isSeparator():
        return []
    out = _lines(where + ".text", a.text()) + _lines(where + ".iconText", a.iconText())
    out += _lines(where + ".toolTip", a.toolTip())
    if a.menu() is not None:
        out += _menu_texts(a.menu(), where + "▸" + a.text())
    return out


def _menu_texts(menu: QMenu, where: str) -> list[tuple[str, str]]:
    out = _lines(where + ".title", menu.title())
    for a in menu.actions():
        out += _action_texts(a, f"{where}▸{a.text()}")
    return out


def visible_texts(win) -> list[tuple[str, str]]:
    """``(where, text)`` for every text ``win`` and its dialogs show (see the module docstring)."""
    out: list[tuple[str, str]] = []
    widgets = [w for w in QApplication.allWidgets() if _owned_by(w, win)]
    for w in widgets:
        if isinstance(w, QMenu):
            out += _menu_texts(w, f"menu({w.title()})")
        else:
            out += _widget_texts(w)
    # pyqtgraph's own scene menu ("Export...") is left out: the timeline turns its plot's
    # menu off (setMenuEnabled(False)), so no click shows it; the test checks that it stays off.
    actions = {id(a): a for a in win.findChildren(QAction)
               if not type(a.parent()).__module__.startswith("pyqtgraph")}
    for w in widgets:
        for a in w.actions():
            actions[id(a)] = a
    for a in actions.values():
        out += _action_texts(a, f"action({a.objectName() or a.text()})")
    for a in win.menuBar().actions():
        out += _action_texts(a, "menubar")
    out += _menu_texts(win.bar_menu(), "bar menu")
    stack = win.undo_stack
    out += [(f"undo entry {i}", stack.command(i).text()) for i in range(stack.count())]
    out += _lines("undo", stack.undoText()) + _lines("redo", stack.redoText())
    out += _lines("status bar", win.statusBar().currentMessage())
    out += _lines("viewport's painted label", win.viewport.label())
    return [(where, text) for where, text in out if text]


@lru_cache(maxsize=1)
def _english_patterns() -> tuple:
    """The English sources that read differently in Japanese, as patterns
    (a ``{placeholder}`` stands for anything), normalised as ``_plain`` does."""
    sources = []
    for m in ET.parse(i18n.ts_path("ja")).iter("message"):
        t = m.find("translation")
        if t is None or t.get("type") in ("unfinished", "vanished", "obsolete"):
            continue
        forms = [f.text or "" for f in t.findall("numerusform")] or [t.text or ""]
        src = m.find("source").text or ""
        if all(f == src for f in forms):
            continue
        sources.append(src)
    patterns = [(label, re.compile(re.escape(_plain(label)))) for label in _engine_labels()]
    for src in sources:
        plain = _plain(src)
        literal = re.sub(r"\{[^{}]*\}|%n", "", plain)
        if not WORD.search(literal):
            continue  # nothing English to see once the placeholders are filled
        parts = re.split(r"\{[^{}]*\}|%n", plain)
        patterns.append((src, re.compile(".+?".join(re.escape(p) for p in parts), re.S)))
    return tuple(patterns)


def _engine_labels() -> list[str]:
    """The engine's words the export dialog shows (format names, options, hints) whose Japanese differs."""
    from app import engine_text
    from app.models import formats

    out = []
    for f in formats.export_formats():
        msgs = [f.label, f.hint] + [o.label for o in f.options] + [c.label for o in f.options
                                                                  for c in (getattr(o, "choices", None) or ())]
        for msg in msgs:
            if msg and engine_text.text(msg, "ja") != str(msg):
                out.append(str(msg))
    return out


def _plain(text: str) -> str:
    return i18n.without_mnemonic(re.sub(r"<[^>]+>", "", text)).strip()


def english_left(texts) -> list[tuple[str, str]]:
    """The texts that are whole English sources of the Japanese catalogue."""
    pats = _english_patterns()
    left = []
    for where, text in texts:
        plain = _plain(text)
        hit = next((src for src, p in pats if p.fullmatch(plain)), None)
        if hit is not None:
            left.append((where, text))
    return left


def japanese_left(texts, allowed=()) -> list[tuple[str, str]]:
    """The texts holding kana or kanji (but the ones in ``allowed``, e.g. 日本語 in View ▸ Language)."""
    return [(where, text) for where, text in texts if JAPANESE.search(text) and text not in allowed]
