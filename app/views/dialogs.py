"""Small dialogs: beat-grid correction, settings."""
from __future__ import annotations

from typing import Optional

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QSlider,
    QVBoxLayout,
)
from .. import i18n
from ..models.project import DEFAULT_SETTINGS


class BeatGridDialog(QDialog):
    """Tempo and first downbeat, each either as the grid has it now or set by hand.

    ``origin`` is ``ProjectModel.grid_origin()``: the tempo shown is the grid's in
    force (a tapped one too), and a line says where it came from (taps, beat edits,
    or the analysis)."""

    def __init__(self, origin: dict, current_bpm: Optional[float], first_downbeat: float,
                 override_downbeat: Optional[float], duration: float, parent=None):
        super().__init__(parent)
        self.setWindowTitle(i18n.tr("Beat Grid"))
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel(i18n.tr("Correct the bar grid when the detected beats are off. "
                                     "Bars then follow the new grid (undoable)."), self))
        self.origin = QLabel(grid_origin_text(origin), self)
        self.origin.setObjectName("gridOrigin")
        self.origin.setWordWrap(True)
        lay.addWidget(self.origin)
        form = QFormLayout()
        self.bpm_override = QCheckBox(i18n.tr("Set tempo by hand"), self)
        self.bpm = QDoubleSpinBox(self)
        self.bpm.setRange(20.0, 400.0)
        self.bpm.setDecimals(2)
        self.bpm.setSuffix(" BPM")
        self.bpm.setValue(current_bpm if current_bpm is not None else origin.get("tempo", 120.0))
        self.bpm_override.setChecked(current_bpm is not None)
        self.down_override = QCheckBox(i18n.tr("Set first downbeat by hand"), self)
        self.downbeat = QDoubleSpinBox(self)
        self.downbeat.setRange(0.0, max(0.0, duration - 0.01))
        self.downbeat.setDecimals(3)
        self.downbeat.setSingleStep(0.01)
        self.downbeat.setSuffix(" s")
        self.downbeat.setValue(override_downbeat if override_downbeat is not None else first_downbeat)
        self.down_override.setChecked(override_downbeat is not None)
        form.addRow(self.bpm_override, self.bpm)
        form.addRow(self.down_override, self.downbeat)
        lay.addLayout(form)
        self.bpm.setEnabled(self.bpm_override.isChecked())
        self.downbeat.setEnabled(self.down_override.isChecked())
        self.bpm_override.toggled.connect(self.bpm.setEnabled)
        self.down_override.toggled.connect(self.downbeat.setEnabled)
        box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        box.accepted.connect(self.accept)
        box.rejected.connect(self.reject)
        lay.addWidget(box)

    def values(self) -> tuple[Optional[float], Optional[float]]:
        bpm = float(self.bpm.value()) if self.bpm_override.isChecked() else None
        down = float(self.downbeat.value()) if self.down_override.isChecked() else None
        return bpm, down


def grid_origin_text(origin: dict) -> str:
    """Where the beat grid in force came from, in words (see ``ProjectModel.grid_origin``)."""
    if not origin:
        return ""
    tempo, detected = f"{origin['tempo']:.2f}", f"{origin['detected']:.2f}"
    if "taps" in origin:
        text = i18n.tr("Now {bpm} BPM: the grid follows your {count} taps ({tapped} BPM) from {seconds} s "
                       "(Tap Tempo).", bpm=tempo, count=origin["taps"], tapped=f"{origin['tap_bpm']:.2f}",
                       seconds=f"{origin['tap_from']:.2f}")
        if origin["edits_after"]:
            text += " " + i18n.tr("Beat edits since: {count}.", count=origin["edits_after"])
        return text + " " + i18n.tr("Detected: {bpm} BPM.", bpm=detected)
    if origin["edits"]:
        return (i18n.tr("Now {bpm} BPM, with {count} beat-by-beat edits.", bpm=tempo, count=origin["edits"])
                + " " + i18n.tr("Detected: {bpm} BPM.", bpm=detected))
    return i18n.tr("Now {bpm} BPM.", bpm=tempo) + " " + i18n.tr("Detected: {bpm} BPM.", bpm=detected)


RHO_STEPS = 20  # the Search balance slider moves in steps of 0.05


class SettingsDialog(QDialog):
    """Search and generation settings of the project."""

    def __init__(self, settings: dict, parent=None):
        super().__init__(parent)
        settings = {**DEFAULT_SETTINGS, **settings}
        self.setWindowTitle(i18n.tr("Project Settings"))
        form = QFormLayout(self)
        # ρ, in words: how much Search follows the bar's music, against variety and the marks
        self.search_balance = QSlider(Qt.Horizontal, self)
        self.search_balance.setObjectName("searchBalance")
        self.search_balance.setRange(0, RHO_STEPS)
        self.search_balance.setValue(round((1.0 - float(settings["rho"])) * RHO_STEPS))
        self.search_balance.setToolTip(i18n.tr("Left: Search picks moves whose energy matches the bar's music. "
                                               "Right: Search picks varied moves, like the ones you marked Good."))
        balance = QHBoxLayout()
        balance.addWidget(QLabel(i18n.tr("music"), self))
        balance.addWidget(self.search_balance, 1)
        balance.addWidget(QLabel(i18n.tr("variety"), self))
        self.music = QDoubleSpinBox(self)
        self.music.setRange(0.0, 100.0)
        self.music.setSingleStep(0.1)
        self.music.setValue(float(settings["music_weight"]))
        self.music.setToolTip(i18n.tr("How strongly Generate picks calm moves for quiet bars and lively ones for loud "
                                      "bars (0: only how well the moves join, the paper's method)"))
        self.fps = QComboBox(self)
        self.fps.addItems(["30", "60"])
        self.fps.setCurrentText(str(int(settings["fps"])))
        self.similarity = QComboBox(self)
        self.similarity.setObjectName("similarityChoice")
        for key, text in similarity_choices():
            self.similarity.addItem(text, key)
        self.similarity.setCurrentIndex(max(0, self.similarity.findData(settings["similarity"])))
        self.similarity.setToolTip(i18n.tr("How Search tells moves alike. The shape of the move over its bar "
                                           "finds a move again when it is danced again; the paper's measure "
                                           "(eigenvectors of the poses) is kept for comparison."))
        self.focus = focus_combo(self, settings["focus"])
        form.addRow(i18n.tr("Search: music ↔ variety"), balance)
        form.addRow(i18n.tr("Search: moves alike by"), self.similarity)
        form.addRow(i18n.tr("Search: focus"), self.focus)
        form.addRow(i18n.tr("Generate: follow the music's loudness"), self.music)
        form.addRow(i18n.tr("Frame rate"), self.fps)
        box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        box.accepted.connect(self.accept)
        box.rejected.connect(self.reject)
        form.addRow(box)

    def values(self) -> dict:
        rho = round(1.0 - self.search_balance.value() / RHO_STEPS, 4)
        return {"rho": rho, "music_weight": float(self.music.value()), "fps": int(self.fps.currentText()),
                "similarity": self.similarity.currentData(), "focus": self.focus.currentData()}


def _recommending(setting: str, choices: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """``choices`` with the default of ``setting`` (``DEFAULT_SETTINGS``) marked as recommended."""
    return [(key, i18n.tr("{choice} (recommended)", choice=text) if key == DEFAULT_SETTINGS[setting] else text)
            for key, text in choices]


def similarity_choices() -> list[tuple[str, str]]:
    return _recommending("similarity", [("moves", i18n.tr("the move's shape")), ("eros", i18n.tr("the paper's (Eros)"))])


def focus_choices() -> list[tuple[str, str]]:
    """Settings ▸ Focus, in words: how fast pages narrow from variety to what you marked."""
    return _recommending("focus", [("paper", i18n.tr("slow (the paper's)")), ("gentle", i18n.tr("gentle")),
                                   ("quick", i18n.tr("quick")), ("instant", i18n.tr("at once"))])


def retitle_focus(box: QComboBox) -> None:
    """The Focus box's words again (after a language switch); the box is as wide as its new words."""
    words = dict(focus_choices())
    for i in range(box.count()):
        box.setItemText(i, words.get(box.itemData(i), box.itemText(i)))
    box.setToolTip(i18n.tr("How fast pages narrow from variety to the moves you marked Good. "
                           "Slow is the paper's schedule; quick found the wanted move most often in our tests."))


def focus_combo(parent, current: str) -> QComboBox:
    """The Focus choice (Settings and the candidate panel show the same one)."""
    box = QComboBox(parent)
    box.setObjectName("focusChoice")
    # Qt's default sizes the box once, at its first show: English words cut to the Japanese width
    box.setSizeAdjustPolicy(QComboBox.AdjustToContents)
    for key, text in focus_choices():
        box.addItem(text, key)
    box.setCurrentIndex(max(0, box.findData(current)))
    retitle_focus(box)
    return box
