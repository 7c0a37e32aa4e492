"""The Library panel: the library's takes with their tempo, and Fix tempo… for one take.

``LibraryPanel(model, fix, curves)`` lists every take (name, BPM, confidence,
segments; an uncertain estimate is marked). **Fix tempo…** (or a double click)
opens ``FixTempoDialog``: the take's own beat curve
(``engine.library.motion_curves.beat_curve``, the beats sit at its dips), its
current beats as thin grey ticks, and a draggable grid over it. The curve is
computed on a worker (``curves``, an ``app.models.library_jobs.TakeCurves``): the
dialog opens at once saying it is computing, the grid works meanwhile, and a
dialog closed first (or replaced by another take's) cancels its job and never
draws a late curve. Drag the first line to move the grid, any other line to
stretch it (that line lands where it is dropped: the tempo follows), or type the
BPM and first beat. On OK ``fix(take_id, bpm, first_beat)`` is called
(``DocumentController.fix_tempo``: one undoable command that cuts the take again).

Below the takes, the selected bar's search filter (issue 25): select takes
(several, with Ctrl or Shift) and **Search only these**; *their whole routines*
widens them to the takes danced with them; a tempo range and a mirror choice
apply too (with no take selected, to every take). **Clear filter** searches the
whole library again. Both call the window's document (``filter_search``,
``clear_filter``): one undoable command each, shown on the candidate panel.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from engine.library.motion_tempo import MAX_BPM, MIN_BPM

from .. import i18n, wording
from ..models.library_jobs import TakeCurves

MAX_LINES = 400  # grid lines drawn at most
GRID_PEN = QColor(255, 170, 60, 200)
CURRENT_PEN = QColor(200, 200, 200, 90)


def take_grid(library, take_id: int) -> tuple[float, float]:
    """``(bpm, first_beat s)`` of a take as cut now: its BPM and its first segment's downbeat."""
    t = library.take(take_id)
    starts = [s.start_frame for s in library.segments if s.take_id == t.id and not s.mirrored]
    return float(t.bpm), (min(starts) / t.fps if starts else 0.0)


class LibraryPanel(QWidget):
    COLUMNS = ("take", "bpm", "confidence", "segments")

    def __init__(self, model, fix: Callable[[int, float, float], None], curves: TakeCurves, parent=None, *,
                 search_filter: Optional[Callable] = None, clear_filter: Optional[Callable[[], None]] = None):
        super().__init__(parent)
        self.model = model
        self.fix = fix
        self.curves = curves
        self.dialog: Optional[FixTempoDialog] = None
        self.table = QTableWidget(0, len(self.COLUMNS), self)
        self.table.setSelectionBehavior(QAbstractItemView.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.ExtendedSelection)  # several takes: Search only these
        self.table.setEditTriggers(QAbstractItemView.NoEditTriggers)
        self.table.verticalHeader().hide()
        head = self.table.horizontalHeader()
        head.setSectionResizeMode(QHeaderView.ResizeToContents)
        head.setSectionResizeMode(0, QHeaderView.Stretch)  # the name gives way (elided), the figures show
        self.table.setTextElideMode(Qt.ElideMiddle)
        self.table.verticalHeader().setDefaultSectionSize(22)
        self.setMinimumWidth(340)
        self.table.cellDoubleClicked.connect(lambda row, _col: self.open_fix_tempo(self._take_at(row)))
        self.fix_button = QPushButton(self)
        self.fix_button.clicked.connect(lambda: self.open_fix_tempo(self.selected_take()))
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.table, 1)
        lay.addWidget(self.fix_button)
        self.texts = i18n.Texts(self)
        self.filter_box = FilterControls(model, self.selected_takes, search_filter, clear_filter, self)
        lay.addWidget(self.filter_box)
        self.texts.add(self.fix_button.setText, lambda: i18n.tr("Fix tempo…"))
        self.texts.add(self.fix_button.setToolTip, lambda: i18n.tr(
            "Show the take's own beats under a grid you can drag, and cut the take again on it"))
        self.texts.add(self._set_headers, lambda: None)
        model.libraryChanged.connect(self.refresh)
        self.refresh()

    def _set_headers(self, _=None) -> None:
        self.table.setHorizontalHeaderLabels([i18n.tr("Take"), i18n.tr("BPM"), i18n.tr("Confidence"),
                                              i18n.tr("Segments")])

    def refresh(self) -> None:
        lib = self.model.library
        if self.dialog is not None and self.dialog.isVisible() and self.dialog.library is not lib:
            self.dialog.reject()  # its take belongs to a library no longer open
        takes = list(lib.takes) if lib is not None else []
        keep = self.selected_take()
        self.table.setRowCount(len(takes))
        for r, t in enumerate(takes):
            name = QTableWidgetItem(wording.take_name(lib, t.path))
            name.setData(Qt.UserRole, int(t.id))
            name.setToolTip(t.path + (f"\n{t.warning}" if t.warning else ""))
            bpm = QTableWidgetItem(f"{t.bpm:.1f}" + (" ?" if t.tempo_uncertain else ""))
            conf = QTableWidgetItem(f"{t.tempo_confidence:.2f}")
            segs = QTableWidgetItem(str(t.n_segments))
            for c, item in enumerate((name, bpm, conf, segs)):
                if t.tempo_uncertain:
                    item.setForeground(QColor(230, 160, 60))
                self.table.setItem(r, c, item)
            if t.id == keep:
                self.table.selectRow(r)
        self.fix_button.setEnabled(bool(takes))

    def _take_at(self, row: int) -> Optional[int]:
        item = self.table.item(row, 0)
        return None if item is None else int(item.data(Qt.UserRole))

    def selected_take(self) -> Optional[int]:
        """The take Fix tempo… opens: the current row when it is selected, else the first selected."""
        rows = self.table.selectionModel().selectedRows() if self.table.selectionModel() else []
        current = self.table.currentRow()
        if any(r.row() == current for r in rows):
            return self._take_at(current)
        return self._take_at(rows[0].row()) if rows else None

    def selected_takes(self) -> list[int]:
        """Every selected take's id, in the table's order."""
        rows = self.table.selectionModel().selectedRows() if self.table.selectionModel() else []
        return [t for t in (self._take_at(r.row()) for r in sorted(rows, key=lambda r: r.row())) if t is not None]

    def open_fix_tempo(self, take_id: Optional[int]) -> Optional["FixTempoDialog"]:
        """Open Fix tempo… for a take (window-modal; OK cuts it again). The dialog
        opens at once; the take's curve is computed on a worker and drawn when it arrives."""
        lib = self.model.library
        if lib is None or take_id is None:
            return None
        if self.dialog is not None and self.dialog.isVisible():
            self.dialog.reject()  # one Fix tempo at a time: the previous take's curve is dropped
        take = lib.take(take_id)
        bpm, first = take_grid(lib, take_id)
        current = np.concatenate([s.beat_frames[:-1] / s.fps for s in lib.segments
                                  if s.take_id == take_id and not s.mirrored] or [np.zeros(0)])
        dlg = FixTempoDialog((take.n_frames - 1) / take.fps, bpm, first, current, wording.take_name(self.model.library, take.path), self,
                             song_note=_song_note(lib, take_id))
        dlg.library = lib
        dlg.accepted.connect(lambda: self.fix(int(take_id), *dlg.values()))
        request = self.curves.start(take_id, dlg.show_curve, dlg.show_error)
        dlg.finished.connect(lambda _result: request.cancel())
        dlg.destroyed.connect(lambda *_: request.cancel())  # the panel (and so the dialog) went first
        dlg.request = request
        self.dialog = dlg
        dlg.open()
        return dlg


def _song_note(lib, take_id: int) -> str:
    """What Fix tempo… does to a take cut on its song's bars (``take_listing``'s notes), or ''."""
    notes = lib.take_notes().get(int(take_id)) or {}
    if not notes.get("song"):
        return ""
    song = Path(str(notes["song"])).name
    if notes.get("offset") is None:
        where = i18n.tr("This take is cut on the bars of its song, {song}.", song=song)
    else:
        where = i18n.tr("This take is cut on the bars of its song, {song}, which it starts {offset:.3f} s into.",
                        song=song, offset=float(notes["offset"]))
    return where + " " + i18n.tr("OK cuts it on the grid below instead, and it is no longer tied to the song; "
                                 "to keep the song and change where the take sits in it, import it again with "
                                 "its song and an offset.")


class FixTempoDialog(QDialog):
    """The take's beat curve under a draggable beat grid; ``values()`` = (bpm, first beat s).
    ``song_note``: said above the curve when the take is cut on its song's bars."""

    def __init__(self, duration: float, bpm: float, first_beat: float, current_beats, name: str, parent=None, *,
                 song_note: str = ""):
        super().__init__(parent)
        self.setWindowTitle(i18n.tr("Fix tempo of {take}", take=name))
        self.resize(900, 420)
        self.duration = float(duration)  # seconds from the take's first frame to its last
        self.library = None  # the library the take is in (set by the panel)
        self.request = None  # the curve's CurveRequest (set by the panel)
        self.curve = None  # the beat curve's plot item, once it arrived
        self.plot = pg.PlotWidget(self)
        self.plot.setBackground("#202020")
        self.plot.hideButtons()
        self.plot.setMouseEnabled(x=True, y=False)
        self.plot.getPlotItem().setLabel("bottom", i18n.tr("time (s)"))
        self.plot.setYRange(0.0, 1.0, padding=0)
        self.plot.setXRange(0.0, min(self.duration, 12.0), padding=0)
        self.status = QLabel(i18n.tr("Computing the take's beat curve…"), self)
        for b in np.asarray(current_beats, dtype=np.float64)[:MAX_LINES]:
            tick = pg.InfiniteLine(pos=float(b), angle=90, movable=False, pen=pg.mkPen(CURRENT_PEN, width=1))
            self.plot.addItem(tick)
        self.lines: list = []
        self.bpm_box = QDoubleSpinBox(self)
        self.bpm_box.setRange(MIN_BPM, MAX_BPM)
        self.bpm_box.setDecimals(3)
        self.bpm_box.setSingleStep(0.5)
        self.first_box = QDoubleSpinBox(self)
        self.first_box.setRange(0.0, max(self.duration, 0.0))
        self.first_box.setDecimals(3)
        self.first_box.setSingleStep(0.01)
        self.first_box.setSuffix(" s")
        half, double = QPushButton(i18n.tr("Halve tempo"), self), QPushButton(i18n.tr("Double tempo"), self)
        half.clicked.connect(lambda: self.set_grid(self.bpm_box.value() / 2, self.first_box.value()))
        double.clicked.connect(lambda: self.set_grid(self.bpm_box.value() * 2, self.first_box.value()))
        form = QFormLayout()
        form.addRow(i18n.tr("Tempo (BPM)"), self.bpm_box)
        form.addRow(i18n.tr("First beat"), self.first_box)
        buttons = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, self)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        row = QHBoxLayout()
        row.addLayout(form)
        row.addWidget(half)
        row.addWidget(double)
        row.addStretch(1)
        row.addWidget(buttons)
        hint = QLabel(i18n.tr("The curve is the take's own movement: its beats are the dips. Drag the first "
                              "orange line to move the grid, any other to stretch it; thicker lines start a "
                              "segment. Grey: the beats it is cut on now."), self)
        hint.setWordWrap(True)
        lay = QVBoxLayout(self)
        lay.addWidget(hint)
        self.song_note = QLabel(song_note, self)
        self.song_note.setObjectName("songNote")
        self.song_note.setWordWrap(True)
        self.song_note.setStyleSheet("color: #e0a040;")
        self.song_note.setVisible(bool(song_note))
        lay.addWidget(self.song_note)
        lay.addWidget(self.status)
        lay.addWidget(self.plot, 1)
        lay.addLayout(row)
        self.set_grid(bpm, first_beat)
        self.bpm_box.valueChanged.connect(lambda v: self.set_grid(v, self.first_box.value()))
        self.first_box.valueChanged.connect(lambda v: self.set_grid(self.bpm_box.value(), v))

    def show_curve(self, times: np.ndarray, speed: np.ndarray) -> None:
        """Draw the take's beat curve ``(times (A,) s, speed (A,))``, which came from the worker."""
        self.curve = self.plot.plot(times, speed, pen=pg.mkPen(QColor(120, 200, 255), width=1.5))
        top = float(np.max(speed)) if len(speed) else 1.0
        self.plot.setYRange(0.0, top * 1.05, padding=0)
        self.status.hide()

    def show_error(self, message: str) -> None:
        """The curve could not be computed: say why (one line); the grid still works."""
        self.status.setText(message)

    def values(self) -> tuple[float, float]:
        return float(self.bpm_box.value()), float(self.first_box.value())

    def beat_times(self) -> np.ndarray:
        bpm, first = self.values()
        period = 60.0 / bpm
        return first + period * np.arange(min(MAX_LINES, int((self.duration - first) / period) + 1))

    def set_grid(self, bpm: float, first_beat: float) -> None:
        """Show (and hold) the grid ``bpm`` from ``first_beat`` s."""
        for box, v in ((self.bpm_box, bpm), (self.first_box, first_beat)):
            box.blockSignals(True)
            box.setValue(float(v))
            box.blockSignals(False)
        times = self.beat_times()
        while len(self.lines) > len(times):
            self.plot.removeItem(self.lines.pop())
        while len(self.lines) < len(times):
            k = len(self.lines)
            ln = pg.InfiniteLine(angle=90, movable=True, hoverPen=pg.mkPen(QColor(255, 220, 150), width=3))
            ln.setZValue(5)
            ln.sigPositionChangeFinished.connect(lambda line, k=k: self.line_moved(k, float(line.value())))
            self.plot.addItem(ln)
            self.lines.append(ln)
        for k, (ln, x) in enumerate(zip(self.lines, times)):
            ln.setPen(pg.mkPen(GRID_PEN, width=3 if k % 4 == 0 else 1))
            ln.blockSignals(True)
            ln.setValue(float(x))
            ln.blockSignals(False)

    def line_moved(self, k: int, x: float) -> None:
        """Grid line ``k`` dropped at ``x`` s: the first moves the grid, another sets the tempo."""
        bpm, first = self.values()
        if k == 0:
            self.set_grid(bpm, x)
        elif x > first:
            self.set_grid(float(np.clip(60.0 * k / (x - first), MIN_BPM, MAX_BPM)), first)
        else:
            self.set_grid(bpm, first)  # dropped before the first beat: put it back


class FilterControls(QGroupBox):
    """The selected bar's search filter: Search only these (the selected takes, or
    all), their whole routines, a tempo range, a mirror choice, and Clear filter."""

    MIRROR = (None, False, True)  # the combo's order: both, originals only, mirrored only

    def __init__(self, model, takes: Callable[[], list], search_filter, clear_filter, parent=None):
        super().__init__(parent)
        self.model, self._takes = model, takes
        self._search_filter, self._clear_filter = search_filter, clear_filter
        self.routines = QCheckBox(self)
        self.tempo = QCheckBox(self)
        self.bpm_min, self.bpm_max = QDoubleSpinBox(self), QDoubleSpinBox(self)
        for box, v in ((self.bpm_min, 90.0), (self.bpm_max, 140.0)):
            box.setRange(MIN_BPM, MAX_BPM)
            box.setDecimals(1)
            box.setValue(v)
            box.setSuffix(" BPM")
            box.setEnabled(False)
        self.tempo.toggled.connect(lambda on: [b.setEnabled(on) for b in (self.bpm_min, self.bpm_max)])
        self.mirror = QComboBox(self)
        self.mirror.addItems(["", "", ""])
        self.only_button, self.clear_button = QPushButton(self), QPushButton(self)
        self.only_button.setObjectName("searchOnlyTheseButton")
        self.clear_button.setObjectName("clearFilterButton")
        self.only_button.clicked.connect(self.apply)
        self.clear_button.clicked.connect(lambda: self._clear_filter and self._clear_filter())
        tempo_row = QHBoxLayout()
        tempo_row.addWidget(self.tempo)
        tempo_row.addWidget(self.bpm_min)
        self.to_label = QLabel(self)
        tempo_row.addWidget(self.to_label)
        tempo_row.addWidget(self.bpm_max)
        tempo_row.addStretch(1)
        buttons = QHBoxLayout()
        buttons.addWidget(self.only_button)
        buttons.addWidget(self.clear_button)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.routines)
        lay.addLayout(tempo_row)
        lay.addWidget(self.mirror)
        lay.addLayout(buttons)
        self.texts = i18n.Texts(self)
        self.texts.add(self.setTitle, lambda: i18n.tr("Filter the bar's search"))
        self.texts.add(self.routines.setText, lambda: i18n.tr("With their whole routines"))
        self.texts.add(self.routines.setToolTip, lambda: i18n.tr("Also the takes danced together with the selected ones"))
        self.texts.add(self.tempo.setText, lambda: i18n.tr("Tempo from"))
        self.texts.add(self.to_label.setText, lambda: i18n.tr("to"))
        self.texts.add(self._name_mirror_choices)
        self.texts.add(self.only_button.setText, lambda: i18n.tr("Search only these"))
        self.texts.add(self.only_button.setToolTip, lambda: i18n.tr(
            "Search the selected bar among the selected takes only (every take when none is selected), "
            "with the tempo range and mirror choice above"))
        self.texts.add(self.clear_button.setText, lambda: i18n.tr("Clear filter"))
        self.texts.add(self.clear_button.setToolTip,
                       lambda: i18n.tr("Search the selected bar over the whole library again"))
        for signal in (model.selectionChanged, model.libraryChanged, model.sessionChanged):
            signal.connect(self.update_buttons)
        self.update_buttons()

    def _name_mirror_choices(self) -> None:
        for i, text in enumerate((i18n.tr("Mirrored and original moves"), i18n.tr("Original moves only"),
                                  i18n.tr("Mirrored moves only"))):
            self.mirror.setItemText(i, text)

    def choices(self) -> dict:
        """What the controls say, as ``filter_search``'s keyword arguments (``takes`` too)."""
        tempo = self.tempo.isChecked()
        return {"takes": self._takes(), "whole_routines": self.routines.isChecked(),
                "bpm_min": self.bpm_min.value() if tempo else None, "bpm_max": self.bpm_max.value() if tempo else None,
                "mirrored": self.MIRROR[max(self.mirror.currentIndex(), 0)]}

    def apply(self) -> None:
        if self._search_filter is None:
            return
        c = self.choices()
        self._search_filter(c.pop("takes"), **c)

    def update_buttons(self, *_) -> None:
        m = self.model
        bar = m.selected_bar
        ready = bool(m.ready and bar is not None)
        self.only_button.setEnabled(ready and self._search_filter is not None)
        self.clear_button.setEnabled(ready and self._clear_filter is not None and m.searches.filter(bar).restricts)


def library_dock(window):
    """The panel in a dock of the main window (``window.model``, ``window.document``),
    hidden at first: View ▸ Library shows it (its ``toggleViewAction``)."""
    panel = LibraryPanel(window.model, window.document.fix_tempo, TakeCurves(window.model, window.document.jobs),
                         search_filter=window.document.filter_search, clear_filter=window.document.clear_filter)
    dock = window.add_dock(panel, lambda: i18n.tr("Library"), "libraryDock", Qt.RightDockWidgetArea)
    dock.hide()
    return dock
