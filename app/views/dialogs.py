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


class BeatGridDialog(QDialog):
    """Tempo and first downbeat, each either detected or set by hand."""

    def __init__(self, detected_bpm: float, current_bpm: Optional[float], first_downbeat: float,
                 override_downbeat: Optional[float], duration: float, parent=None):
        super().__init__(parent)
        self.setWindowTitle(self.tr("Beat Grid"))
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel(self.tr("Correct the bar grid when the detected beats are off. "
                                     "Bars then follow the new grid (undoable)."), self))
        form = QFormLayout()
        self.bpm_override = QCheckBox(self.tr("Set tempo by hand"), self)
        self.bpm = QDoubleSpinBox(self)
        self.bpm.setRange(20.0, 400.0)
        self.bpm.setDecimals(2)
        self.bpm.setSuffix(" BPM")
        self.bpm.setValue(current_bpm if current_bpm is not None else detected_bpm)
        self.bpm_override.setChecked(current_bpm is not None)
        self.down_override = QCheckBox(self.tr("Set first downbeat by hand"), self)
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


RHO_STEPS = 20  # the Search balance slider moves in steps of 0.05


class SettingsDialog(QDialog):
    """Search and generation settings of the project."""

    def __init__(self, settings: dict, parent=None):
        super().__init__(parent)
        self.setWindowTitle(self.tr("Project Settings"))
        form = QFormLayout(self)
        # ρ, in words: how much Search follows the bar's music, against variety and the marks
        self.search_balance = QSlider(Qt.Horizontal, self)
        self.search_balance.setObjectName("searchBalance")
        self.search_balance.setRange(0, RHO_STEPS)
        self.search_balance.setValue(round((1.0 - float(settings.get("rho", 0.5))) * RHO_STEPS))
        self.search_balance.setToolTip(self.tr("Left: Search picks moves whose energy matches the bar's music. "
                                               "Right: Search picks varied moves, like the ones you marked Good."))
        balance = QHBoxLayout()
        balance.addWidget(QLabel(self.tr("music"), self))
        balance.addWidget(self.search_balance, 1)
        balance.addWidget(QLabel(self.tr("variety"), self))
        self.music = QDoubleSpinBox(self)
        self.music.setRange(0.0, 100.0)
        self.music.setSingleStep(0.1)
        self.music.setValue(float(settings.get("music_weight", 1.0)))
        self.music.setToolTip(self.tr("How strongly Generate picks calm moves for quiet bars and lively ones for loud "
                                      "bars (0: only how well the moves join, the paper's method)"))
        self.fps = QComboBox(self)
        self.fps.addItems(["30", "60"])
        self.fps.setCurrentText(str(int(settings.get("fps", 30))))
        form.addRow(self.tr("Search: music ↔ variety"), balance)
        form.addRow(self.tr("Generate: follow the music's loudness"), self.music)
        form.addRow(self.tr("Frame rate"), self.fps)
        box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        box.accepted.connect(self.accept)
        box.rejected.connect(self.reject)
        form.addRow(box)

    def values(self) -> dict:
        rho = round(1.0 - self.search_balance.value() / RHO_STEPS, 4)
        return {"rho": rho, "music_weight": float(self.music.value()), "fps": int(self.fps.currentText())}
