"""The window's prompter: the document's questions as dialogs, its messages in the status bar."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from PySide6.QtWidgets import QFileDialog, QMessageBox

from ..prompter import Prompter
from .. import i18n


class WindowPrompter(Prompter):
    """``Prompter`` with dialogs parented to ``window`` (when ``interactive``)."""

    def __init__(self, window, interactive: bool = True):
        super().__init__(interactive)
        self.window = window

    def status(self, message: str, ms: int) -> None:
        self.window.statusBar().showMessage(message, ms)

    def dialog_ask(self, title, text, choices, default) -> str:
        box = QMessageBox(QMessageBox.Question, title, text, QMessageBox.NoButton, self.window)
        buttons = {}
        for a, label in choices:
            role = QMessageBox.RejectRole if a == default else QMessageBox.AcceptRole
            buttons[box.addButton(label, role)] = a
        box.exec()
        return buttons.get(box.clickedButton(), default)

    def dialog_unsaved(self) -> str:
        w = self.window
        r = QMessageBox.question(w, i18n.tr("Furitsuke"), i18n.tr("Save changes to this project first?"),
                                 QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel, QMessageBox.Save)
        return {QMessageBox.Save: "save", QMessageBox.Discard: "discard"}.get(r, "cancel")

    def dialog_locate(self, kind, missing, start_dir) -> Optional[str]:
        w = self.window
        name = Path(missing).name
        if kind == "model":  # Cancel: the VMD files are read on the standard MMD skeleton
            answer, _ = QFileDialog.getOpenFileName(w, i18n.tr("Model (PMX/PMD) the motion was made for"), start_dir,
                                                    i18n.tr("MMD models (*.pmx *.pmd);;All files (*)"))
            return answer or None
        filt = (i18n.tr("Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)") if kind == "song"
                else i18n.tr("Motion libraries (*.sqlite *.db);;All files (*)"))
        answer, _ = QFileDialog.getOpenFileName(w, i18n.tr("Locate {name}…", name=name), start_dir, filt)
        return answer or None

    def dialog_save_path(self, suggested) -> Optional[str]:
        w = self.window
        path, _ = QFileDialog.getSaveFileName(w, i18n.tr("Save Project"), suggested,
                                              i18n.tr("Furitsuke projects (*.furitsuke)"))
        return path or None

    def dialog_error(self, message) -> None:
        QMessageBox.warning(self.window, i18n.tr("Furitsuke"), message)
