"""An undo entry's words in the current language, again after a language switch.

A command's text is set once, in the language of the moment, and Qt keeps
that string. So each command keeps ``say``, the function that words it
(``said(cmd, lambda: i18n.tr("Lock {bars}", bars=...))``), and after View ▸
Language the document calls ``say_again(stack)``: every entry, undone or not,
is worded again, and the Undo and Redo actions, which read the stack's texts,
follow. An entry with no ``say`` (none of ours) keeps its text.
"""
from __future__ import annotations

from typing import Callable

from PySide6.QtGui import QUndoCommand, QUndoStack


def said(cmd: QUndoCommand, say: Callable[[], str]) -> QUndoCommand:
    """``cmd`` worded by ``say()`` now, and by ``say_again`` after each switch."""
    cmd.say = say
    cmd.setText(say())
    return cmd


def say_again(stack: QUndoStack) -> None:
    """Every entry of ``stack`` worded again in the current language."""
    for i in range(stack.count()):
        cmd = stack.command(i)
        say = getattr(cmd, "say", None)
        if say is not None:
            cmd.setText(say())
