"""File ▸ Export: one dialog for every format (VMD for MMD, VRMA for VRM avatars, GLB for
Blender/Unity, BVH), remembering the last format, folder and options (QSettings)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

# (format, extension, what the user reads in the list)
FORMATS = [
    ("vmd", ".vmd", "VMD — MikuMikuDance"),
    ("vrma", ".vrma", "VRMA — VRM avatars (VRoid, three-vrm)"),
    ("glb", ".glb", "GLB — Blender, Unity, Godot, three.js"),
    ("bvh", ".bvh", "BVH — motion capture tools"),
]
KEY = "export/"


@dataclass
class ExportChoice:
    path: str
    fmt: str
    options: dict = field(default_factory=dict)


class ExportDialog(QDialog):
    """Format, file and the format's options. ``choice()`` after ``exec()`` (or ``accept()`` in tests)."""

    def __init__(self, settings, suggestion: str = "dance.bvh", parent=None):
        """``suggestion``: the window's proposed file (its name is kept; its folder is used
        until the user has exported somewhere, then the last folder is)."""
        super().__init__(parent)
        self.settings = settings
        self.setWindowTitle(self.tr("Export Dance"))
        lay = QVBoxLayout(self)
        form = QFormLayout()
        self.format = QComboBox(self)
        for fmt, ext, label in FORMATS:
            self.format.addItem(self.tr(label), fmt)
        names = [f for f, _, _ in FORMATS]
        last = str(settings.value(KEY + "format", "vmd"))
        self.format.setCurrentIndex(names.index(last) if last in names else 0)
        form.addRow(self.tr("Format"), self.format)
        row = QHBoxLayout()
        self.path = QLineEdit(self)
        self.path.setMinimumWidth(380)
        suggested = Path(suggestion)
        default = suggested.parent if suggested.is_absolute() else Path.home()
        folder = str(settings.value(KEY + "folder", str(default)))
        self.path.setText(str(Path(folder) / (suggested.stem + self.extension())))
        browse = QPushButton(self.tr("Browse…"), self)
        browse.clicked.connect(self._browse)
        row.addWidget(self.path, 1)
        row.addWidget(browse)
        holder = QWidget(self)
        holder.setLayout(row)
        form.addRow(self.tr("File"), holder)
        # VMD options
        self.arm_angle = QDoubleSpinBox(self)
        self.arm_angle.setRange(-10.0, 80.0)
        self.arm_angle.setSuffix("°")
        self.arm_angle.setValue(float(settings.value(KEY + "arm_angle", 37.0)))
        self.leg_ik = QComboBox(self)
        self.leg_ik.addItem(self.tr("FK legs, IK off (default)"), "off")
        self.leg_ik.addItem(self.tr("Bake IK targets (feet planted in MMD)"), "baked")
        self.leg_ik.setCurrentIndex(1 if settings.value(KEY + "leg_ik", "off") == "baked" else 0)
        self.model = QLineEdit(self)
        self.model.setPlaceholderText(self.tr("optional: your model's .pmx for its rest pose and leg length"))
        self.model.setText(str(settings.value(KEY + "model", "") or ""))
        self.mesh = QCheckBox(self.tr("Include a simple figure mesh"), self)
        self.mesh.setChecked(str(settings.value(KEY + "mesh", "true")).lower() != "false")
        self.vmd_rows = [(self.tr("Arm angle (A-stance)"), self.arm_angle), (self.tr("Legs"), self.leg_ik),
                         (self.tr("MMD model"), self.model)]
        for label, w in self.vmd_rows:
            form.addRow(label, w)
        form.addRow("", self.mesh)
        self.form = form
        lay.addLayout(form)
        self.hint = QLabel(self)
        self.hint.setWordWrap(True)
        lay.addWidget(self.hint)
        box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        box.button(QDialogButtonBox.Ok).setText(self.tr("Export"))
        box.accepted.connect(self.accept)
        box.rejected.connect(self.reject)
        lay.addWidget(box)
        self.format.currentIndexChanged.connect(self._format_changed)
        self._format_changed()

    def fmt(self) -> str:
        return self.format.currentData()

    def extension(self) -> str:
        return dict((f, e) for f, e, _ in FORMATS)[self.fmt()]

    def _format_changed(self, *_):
        fmt = self.fmt()
        for label, w in self.vmd_rows:
            self.form.setRowVisible(w, fmt == "vmd")
        self.form.setRowVisible(self.mesh, fmt == "glb")
        p = Path(self.path.text() or "dance")
        if p.suffix.lower() != self.extension():
            self.path.setText(str(p.with_suffix(self.extension())))
        self.hint.setText({
            "vmd": self.tr("In MMD: select your model, File ▸ Load motion data. Frame 0 is the song's start."),
            "vrma": self.tr("For VRM avatars: load it as a VRM Animation (three-vrm, VRoid apps)."),
            "glb": self.tr("In Blender: File ▸ Import ▸ glTF 2.0 (scene at 30 fps): an armature with the dance."),
            "bvh": self.tr("BVH in centimetres, for motion-capture tools."),
        }[fmt])

    def _browse(self):
        ext = self.extension()
        path, _ = QFileDialog.getSaveFileName(self, self.tr("Export Dance"), self.path.text(),
                                              f"{self.format.currentText()} (*{ext})")
        if path:
            if not Path(path).suffix:
                path += ext
            self.path.setText(path)

    def choice(self) -> ExportChoice:
        """What the user chose; also remembered for next time."""
        fmt = self.fmt()
        path = self.path.text().strip()
        if path and not Path(path).suffix:
            path += self.extension()
        options = {}
        if fmt == "vmd":
            options = {"arm_angle": float(self.arm_angle.value()), "leg_ik": self.leg_ik.currentData(),
                       "model": self.model.text().strip() or None}
        elif fmt == "glb":
            options = {"mesh": self.mesh.isChecked()}
        s = self.settings
        s.setValue(KEY + "format", fmt)
        if path:
            s.setValue(KEY + "folder", str(Path(path).resolve().parent))
        s.setValue(KEY + "arm_angle", float(self.arm_angle.value()))
        s.setValue(KEY + "leg_ik", self.leg_ik.currentData())
        s.setValue(KEY + "model", self.model.text().strip())
        s.setValue(KEY + "mesh", "true" if self.mesh.isChecked() else "false")
        s.sync()
        return ExportChoice(path=path, fmt=fmt, options=options)
