"""File ▸ Import Motion with Its Song…: motion files and the song they were danced to.

MMD dances and many mocap sets come with their music. Given it, the takes are cut
on the song's bars (``library import --song``): the dialog asks for the motion
files, the **Song the motion was danced to**, and the offset (the song time at the
take's first frame), found from the motion unless the creator gives it.
``choice()`` is ``(paths, song, offset or None)``.
"""
from __future__ import annotations

import os

from PySide6.QtWidgets import (
    QCheckBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QWidget,
)

from .. import i18n
from .. import settings as app_settings



class ImportWithSongDialog(QDialog):
    def __init__(self, motion_patterns: str, parent=None):
        super().__init__(parent)
        self.setObjectName("importWithSong")
        self.setWindowTitle(i18n.tr("Import Motion with Its Song"))
        self.motion_patterns = motion_patterns
        self.paths: list[str] = []
        form = QFormLayout(self)
        self.motions = QLineEdit(self)
        self.motions.setReadOnly(True)
        form.addRow(i18n.tr("Motion files"), self._with_button(self.motions, self.choose_motions))
        self.song = QLineEdit(self)
        self.song.setObjectName("songTheMotionWasDancedTo")
        self.song.textChanged.connect(self._update)
        form.addRow(i18n.tr("Song the motion was danced to"), self._with_button(self.song, self.choose_song))
        self.find = QCheckBox(i18n.tr("Find the offset from the motion"), self)
        self.find.setChecked(True)
        self.offset = QDoubleSpinBox(self)
        self.offset.setRange(-600.0, 3600.0)
        self.offset.setDecimals(3)
        self.offset.setSuffix(i18n.tr(" s"))
        self.offset.setToolTip(i18n.tr("The time in the song at the take's first frame"))
        self.find.toggled.connect(self._update)
        form.addRow(i18n.tr("Offset"), self.find)
        form.addRow("", self.offset)
        note = QLabel(i18n.tr("The takes are cut on the song's bars instead of the beats guessed from the body."), self)
        note.setWordWrap(True)
        form.addRow(note)
        self.box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        self.box.accepted.connect(self.accept)
        self.box.rejected.connect(self.reject)
        form.addRow(self.box)
        self._update()

    def _with_button(self, edit: QLineEdit, choose) -> QWidget:
        w = QWidget(self)
        lay = QHBoxLayout(w)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(edit, 1)
        b = QPushButton(i18n.tr("Choose…"), w)
        b.clicked.connect(choose)
        lay.addWidget(b)
        return w

    def choose_motions(self) -> None:
        paths, _ = QFileDialog.getOpenFileNames(self, i18n.tr("Import Motion Files"), app_settings.start_folder("motion"),
                                                i18n.tr("Motion files ({patterns})", patterns=self.motion_patterns))
        if paths:
            app_settings.remember_folder("motion", paths[0])
            self.set_motions(paths)

    def choose_song(self) -> None:
        start = os.path.dirname(self.paths[0]) if self.paths else app_settings.start_folder("song")
        path, _ = QFileDialog.getOpenFileName(self, i18n.tr("Song the motion was danced to"), start,
                                              i18n.tr("Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)"))
        if path:
            self.song.setText(path)

    def set_motions(self, paths) -> None:
        self.paths = [str(p) for p in paths]
        self.motions.setText("; ".join(os.path.basename(p) for p in self.paths))
        self._update()

    def _update(self, *_) -> None:
        self.offset.setEnabled(not self.find.isChecked())
        self.box.button(QDialogButtonBox.Ok).setEnabled(bool(self.paths) and bool(self.song.text().strip()))

    def choice(self) -> tuple[list[str], str, "float | None"]:
        return (list(self.paths), self.song.text().strip(),
                None if self.find.isChecked() else float(self.offset.value()))
