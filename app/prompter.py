"""Questions to the user, and what the user is told, in one place (``Prompter``).

The ``DocumentController`` asks through one: the window gives one that shows
dialogs (``app.main``), tests answer through ``answer_hook`` and
``locate_hook``, or the ``FURITSUKE_ANSWER_<KEY>`` / ``FURITSUKE_LOCATE_<KIND>``
environment variables (subprocess tests).
"""
from __future__ import annotations

import logging
import os
from typing import Callable, Optional

from . import engine_text, i18n

log = logging.getLogger("furitsuke.app")


class Prompter:
    """Questions to the user, and what the user is told, in one place.

    This base class never shows a dialog: a question is answered by
    ``answer_hook(key, text, answers)`` or ``FURITSUKE_ANSWER_<KEY>``, else by
    its default (always the answer that changes nothing); every error is kept
    in ``errors``. The window's prompter (``app.views.prompter``) shows the
    dialogs when ``interactive``.
    """

    def __init__(self, interactive: bool = False):
        self.interactive = interactive
        self.errors: list[str] = []
        self.answer_hook: Optional[Callable[[str, str, list], str]] = None
        self.locate_hook: Optional[Callable[[str, str], Optional[str]]] = None
        self.last_question = None  # (key, title, text, choices) of the last ask()

    def _answer(self, key: str, text: str, answers: list[str]) -> Optional[str]:
        """The test hooks' answer, if they give one of ``answers``."""
        if self.answer_hook is not None:
            a = self.answer_hook(key, text, answers)
            return a if a in answers else None
        a = os.environ.get(f"FURITSUKE_ANSWER_{key.upper()}", "").lower()
        return a if a in answers else None

    def ask(self, key: str, title: str, text: str, choices: list[tuple[str, str]], default: str) -> str:
        """A question with a few answers; returns the chosen answer's id.
        ``choices`` are ``(answer, button label)`` pairs."""
        answers = [a for a, _ in choices]
        self.last_question = (key, title, text, list(choices))
        a = self._answer(key, text, answers)
        if a is None and self.answer_hook is not None:
            return default
        if a is not None:
            return a
        if not self.interactive:
            return default
        return self.dialog_ask(title, text, choices, default)

    def unsaved_changes(self) -> str:
        """Save, discard or cancel (``"save"|"discard"|"cancel"``) the unsaved
        changes before they would be lost. Without a dialog: discard."""
        a = self._answer("unsaved", "", ["save", "discard", "cancel"])
        if a is not None:
            return a
        return self.dialog_unsaved() if self.interactive else "discard"

    def locate_file(self, kind: str, missing: str, start_dir: str = "") -> Optional[str]:
        """Where a project's song or library (``kind``) that is not at ``missing``
        is now, or (``kind`` "model", ``missing`` "") the model VMD files to import were
        made for: an existing file's absolute path, or None (Cancel).
        Hooks: ``locate_hook(kind, missing)``, ``FURITSUKE_LOCATE_SONG|LIBRARY|MODEL``."""
        env = f"FURITSUKE_LOCATE_{kind.upper()}"
        if self.locate_hook is not None:
            answer = self.locate_hook(kind, missing)
        elif env in os.environ:
            answer = os.environ[env]
        elif not self.interactive:
            answer = None
        else:
            answer = self.dialog_locate(kind, missing, start_dir)
        if not answer:
            return None
        answer = str(answer)
        if not os.path.isfile(answer):
            self.show_error(i18n.tr("{path}: not found (or not a file)", path=answer))
            return None
        return os.path.abspath(answer)

    def motion_model(self, start_dir: str = "") -> Optional[str]:
        """The PMX/PMD model the VMD files to import were made for, or None: skipped
        (they are read on the standard MMD skeleton). Hooks as ``locate_file("model", "")``."""
        return self.locate_file("model", "", start_dir)

    def save_path(self, suggested: str) -> Optional[str]:
        """Where to save the project (Save As); None: cancelled."""
        return self.dialog_save_path(suggested) if self.interactive else None

    def show_error(self, message, details: str = "", *, dialog: bool = True) -> None:
        """One line to the user (never a traceback); the details go to the log.
        ``message`` may be an engine error: it is said in the editor's language.
        ``dialog=False``: the status bar only (a crash that repeats)."""
        if isinstance(message, BaseException):
            message = engine_text.error_text(message)
        message = str(message).strip().splitlines()[0] if str(message).strip() else i18n.tr("Unknown error")
        self.errors.append(message)
        if details:
            log.error("%s\n%s", message, details)
        self.status(message, 10000)
        if self.interactive and dialog:
            self.dialog_error(message)

    def info(self, message: str) -> None:
        self.status(message, 8000)

    # What the window's prompter shows; here, nothing.
    def status(self, message: str, ms: int) -> None:
        log.info("%s", message)

    def dialog_ask(self, title, text, choices, default) -> str:
        return default

    def dialog_unsaved(self) -> str:
        return "discard"

    def dialog_locate(self, kind, missing, start_dir) -> Optional[str]:
        return None

    def dialog_save_path(self, suggested) -> Optional[str]:
        return None

    def dialog_error(self, message) -> None:
        pass
