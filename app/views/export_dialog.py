"""File ▸ Export: one dialog for every format of the engine's format table
(``engine.formats.table``, read through ``app.models.formats``: VMD for MMD, VRMA
for VRM avatars, GLB for Blender/Unity, BVH, ...), with one widget per option of
the format, remembering the last format, folder and options (QSettings
``export/<option>``)."""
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
from .. import engine_text, i18n
from ..models import formats
from ..models.export import group_folder

KEY = "export/"
DEFAULT_KEY = KEY + "default/"  # each option's default when its value was remembered


def _remembered(settings, option: formats.Option):
    """The value remembered for ``option`` (QSettings' text), or None for its default: a value that was
    only the default of its day (noted beside it, or one of the table's ``former_defaults`` from before
    that was noted) follows today's default, so a changed default reaches those who never chose."""
    saved = settings.value(KEY + option.name, None)
    if saved is None:
        return None
    then = settings.value(DEFAULT_KEY + option.name, None)
    left = str(saved) == str(then) if then is not None else str(saved) in {_stored(v) for v in option.former_defaults}
    return None if left else saved


@dataclass
class ExportChoice:
    path: str
    fmt: str
    options: dict = field(default_factory=dict)
    dancer: str | None = None  # a group's: "current" or "all"; None for one dancer


def _option_widget(parent, option: formats.Option, saved) -> QWidget:
    """The widget for one option of the table, showing ``saved`` (QSettings' text) or the default."""
    kind = option.kind
    if kind == "number":
        w = QDoubleSpinBox(parent)
        w.setRange(*option.bounds)
        w.setSuffix(option.unit)
        w.setValue(float(option.default if saved is None else saved))
    elif kind == "choice":
        w = QComboBox(parent)
        for c in option.choices:
            w.addItem(engine_text.text(c.label), c.value)
        w.setCurrentIndex(max(0, w.findData(option.default if saved is None else str(saved))))
    elif kind == "file":
        w = QLineEdit(parent)
        if option.placeholder is not None:
            w.setPlaceholderText(engine_text.text(option.placeholder))
        w.setText(str(saved or ""))
    else:  # "switch"
        w = QCheckBox(engine_text.text(option.label), parent)
        w.setChecked(bool(option.default) if saved is None else str(saved).lower() != "false")
    return w


def _option_value(option: formats.Option, w: QWidget):
    """What ``w`` says, as the writer's keyword takes it."""
    if option.kind == "number":
        return float(w.value())
    if option.kind == "choice":
        return w.currentData()
    if option.kind == "file":
        return w.text().strip() or None
    return w.isChecked()


def _stored(value) -> object:
    """An option's value as QSettings keeps it (an ini file keeps text: bools as "true"/"false")."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return "" if value is None else value


class ExportDialog(QDialog):
    """Format, file and the format's options. ``choice()`` after ``exec()`` (or ``accept()`` in tests)."""

    def __init__(self, settings, suggestion: str = "dance.bvh", parent=None, *, current_dancer: str | None = None):
        """``suggestion``: the window's proposed file (its name is kept; its folder is used
        until the user has exported somewhere, then the last folder is); ``current_dancer``: a
        group's current dancer (the choice of it or every dancer is offered), None for one."""
        super().__init__(parent)
        self.settings = settings
        self.setWindowTitle(i18n.tr("Export Dance"))
        lay = QVBoxLayout(self)
        form = QFormLayout()
        self.format = QComboBox(self)
        for f in formats.export_formats():
            self.format.addItem(engine_text.text(f.label), f.name)
        last = str(settings.value(KEY + "format", formats.export_formats()[0].name))
        self.format.setCurrentIndex(max(0, self.format.findData(last)))
        form.addRow(i18n.tr("Format"), self.format)
        self.dancer = None
        if current_dancer is not None:
            self.dancer = QComboBox(self)
            self.dancer.addItem(current_dancer, "current")
            self.dancer.addItem(i18n.tr("Every dancer"), "all")
            self.dancer.setCurrentIndex(max(0, self.dancer.findData(str(settings.value(KEY + "dancer", "current")))))
            form.addRow(i18n.tr("Dancers"), self.dancer)
        row = QHBoxLayout()
        self.path = QLineEdit(self)
        self.path.setMinimumWidth(380)
        suggested = Path(suggestion)
        default = suggested.parent if suggested.is_absolute() else Path.home()
        folder = str(settings.value(KEY + "folder", str(default)))
        self.path.setText(str(Path(folder) / (suggested.stem + self.extension())))
        browse = QPushButton(i18n.tr("Browse…"), self)
        browse.clicked.connect(self._browse)
        row.addWidget(self.path, 1)
        row.addWidget(browse)
        # the row itself, not a widget holding it: a holder's own margins put "File" at its top
        form.addRow(i18n.tr("File"), row)
        self.option_widgets: dict[tuple[str, str], QWidget] = {}
        for f in formats.export_formats():
            for o in f.options:
                w = _option_widget(self, o, _remembered(settings, o))
                self.option_widgets[(f.name, o.name)] = w
                form.addRow("" if o.kind == "switch" else engine_text.text(o.label), w)
        self.form = form
        lay.addLayout(form)
        self.hint = QLabel(self)
        self.hint.setWordWrap(True)
        lay.addWidget(self.hint)
        box = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        box.button(QDialogButtonBox.Ok).setText(i18n.tr("Export"))
        box.accepted.connect(self.accept)
        box.rejected.connect(self.reject)
        lay.addWidget(box)
        self.format.currentIndexChanged.connect(self._format_changed)
        if self.dancer is not None:  # the hint names the folder every dancer's file goes in
            self.dancer.currentIndexChanged.connect(self._say_hint)
            self.path.textChanged.connect(self._say_hint)
        self._format_changed()

    def fmt(self) -> str:
        return self.format.currentData()

    def extension(self) -> str:
        return formats.format_named(self.fmt()).suffix

    def option(self, name: str, fmt: str | None = None) -> QWidget:
        """The widget of option ``name`` of ``fmt`` (default: the chosen format)."""
        return self.option_widgets[(fmt or self.fmt(), name)]

    def _format_changed(self, *_):
        fmt = self.fmt()
        for (owner, _), w in self.option_widgets.items():
            self.form.setRowVisible(w, owner == fmt)
        p = Path(self.path.text() or "dance")
        if p.suffix.lower() != self.extension():
            self.path.setText(str(p.with_suffix(self.extension())))
        self._say_hint()

    def _say_hint(self, *_):
        fmt = self.fmt()
        hint = engine_text.text(formats.format_named(fmt).hint)
        if self.dancer is not None and self.dancer.currentData() == "all":
            hint += "\n" + (i18n.tr("Every dancer on the stage, in one scene.") if fmt == "glb" else
                            i18n.tr("One file per dancer, named by dancer, in the folder {folder}.",
                                    folder=group_folder(self.path.text().strip() or "dance")))
        if self.hint.text() != hint:
            self.hint.setText(hint)

    def _browse(self):
        ext = self.extension()
        path, _ = QFileDialog.getSaveFileName(self, i18n.tr("Export Dance"), self.path.text(),
                                              f"{self.format.currentText()} (*{ext})")
        if path:
            if not Path(path).suffix:
                path += ext
            self.path.setText(path)

    def choice(self) -> ExportChoice:
        """What the user chose; also remembered for next time (every format's options)."""
        fmt = self.fmt()
        path = self.path.text().strip()
        if path and not Path(path).suffix:
            path += self.extension()
        options = {o.name: _option_value(o, self.option(o.name)) for o in formats.format_named(fmt).options}
        s = self.settings
        s.setValue(KEY + "format", fmt)
        dancer = None if self.dancer is None else self.dancer.currentData()
        if dancer is not None:
            s.setValue(KEY + "dancer", dancer)
        if path:
            s.setValue(KEY + "folder", str(Path(path).resolve().parent))
        for f in formats.export_formats():
            for o in f.options:
                s.setValue(KEY + o.name, _stored(_option_value(o, self.option(o.name, f.name))))
                s.setValue(DEFAULT_KEY + o.name, _stored(o.default))
        s.sync()
        return ExportChoice(path=path, fmt=fmt, options=options, dancer=dancer)
