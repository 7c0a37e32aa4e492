"""The beat grid beat by beat on the timeline: drag a beat, insert/delete one, tempo from a bar,
halve/double, tap tempo.

``BeatGridEditor(model, push, timeline, position)`` puts a thin draggable line on
every beat of the timeline (``timeline.plot``) and offers ``actions`` for a menu;
every edit becomes one undoable command (``app.commands.beat_grid``) saved in the
project. ``position()`` gives the play head's time (s): Insert, Delete and Tap
act there. Tap: press T in time with the music; after ``MIN_TAPS`` taps and a
pause of ``TAP_PAUSE_S`` (or Enter) the grid follows the taps' tempo and phase.
The lines are drawn for the visible part of the song only (a long song at full
zoom would need thousands).
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QColor, QKeySequence
from PySide6.QtWidgets import QInputDialog

from engine.beat_grid import MIN_TAPS

from .. import i18n
from ..commands.beat_grid import try_grid_edit

TAP_PAUSE_S = 2.0  # a pause this long ends a run of taps
MAX_LINES = 400  # beat lines drawn at most (zoom in to drag beats of a long song)
BEAT_PEN = QColor(255, 255, 255, 90)


class BeatGridEditor(QObject):
    tapsChanged = Signal(int)  # taps so far in the current run
    editFailed = Signal(str)

    def __init__(self, model, push: Callable, timeline=None, position: Optional[Callable[[], float]] = None,
                 parent=None):
        super().__init__(parent)
        self.model = model
        self.push = push
        self.timeline = timeline
        self.position = position or (lambda: 0.0)
        self._taps: list[float] = []
        self._tap_timer = QTimer(self)
        self._tap_timer.setSingleShot(True)
        self._tap_timer.timeout.connect(self.finish_taps)
        self._lines: list = []  # one per beat in view
        self._spare: list = []  # hidden, for when more beats come into view
        self._pens = None  # (pen, hover pen), made with the first line
        self.actions = self._make_actions()
        if timeline is not None:
            # a new song, a rejected edit, a scroll or zoom (every frame while the play head is
            # followed): the lines are moved once the event loop is free, once for them all
            self._refresh_timer = QTimer(self)
            self._refresh_timer.setSingleShot(True)
            self._refresh_timer.timeout.connect(self.refresh_lines)
            model.songChanged.connect(self._refresh_timer.start)
            model.gridRejected.connect(lambda *_: self._refresh_timer.start())
            timeline.plot.getViewBox().sigXRangeChanged.connect(lambda *_: self._refresh_timer.start())
            self.refresh_lines()

    # ------------------------------------------------------------------ edits
    def _edit(self, edit: dict) -> bool:
        err = try_grid_edit(self.model, self.push, edit)
        if err:
            self.editFailed.emit(err)
        return err is None

    def beats(self) -> np.ndarray:
        song = self.model.song
        return np.zeros(0) if song is None else np.asarray(song.beats)

    def nearest_beat(self, t: float) -> Optional[int]:
        b = self.beats()
        return int(np.argmin(np.abs(b - t))) if len(b) else None

    def move_beat(self, beat: int, t: float) -> bool:
        return self._edit({"op": "move", "beat": int(beat), "time": float(t)})

    def insert_beat(self, t: Optional[float] = None) -> bool:
        return self._edit({"op": "insert", "time": float(self.position() if t is None else t)})

    def delete_beat(self, beat: Optional[int] = None) -> bool:
        beat = self.nearest_beat(self.position()) if beat is None else beat
        return beat is not None and self._edit({"op": "delete", "beat": int(beat)})

    def tempo_from_bar(self, bar: int, bpm: float) -> bool:
        return self._edit({"op": "tempo", "bar": int(bar), "bpm": float(bpm)})

    def scale(self, factor: float, bar: int = 0) -> bool:
        return self._edit({"op": "scale", "factor": float(factor), "bar": int(bar)})

    def tap(self, t: Optional[float] = None) -> int:
        """One tap at ``t`` (default: the play head); returns the taps in this run."""
        t = float(self.position() if t is None else t)
        if self._taps and (t - self._taps[-1] > TAP_PAUSE_S or t <= self._taps[-1]):
            self._taps = []
        self._taps.append(t)
        self._tap_timer.start(int(TAP_PAUSE_S * 1000))
        self.tapsChanged.emit(len(self._taps))
        return len(self._taps)

    def finish_taps(self) -> bool:
        """End the run of taps: with ``MIN_TAPS`` or more, the grid follows them (one command)."""
        self._tap_timer.stop()
        taps, self._taps = self._taps, []
        self.tapsChanged.emit(0)
        if len(taps) < MIN_TAPS:
            if taps:
                self.editFailed.emit(i18n.tr("Tap at least {needed} beats in time with the music (you tapped {count}).",
                                             needed=MIN_TAPS, count=len(taps)))
            return False
        return self._edit({"op": "taps", "times": taps})

    # ------------------------------------------------------------------ the view
    def refresh_lines(self) -> None:
        """One draggable line per visible beat (dragging one moves that beat).

        Called on every change of the view (a scroll, the play head followed):
        the lines are kept and moved, and new ones made only when more beats are
        in view than ever before (making 150 pyqtgraph lines takes a start 0.2 s)."""
        tl = self.timeline
        if tl is None:
            return
        b = self.beats()
        idx = np.zeros(0, dtype=int)
        if len(b):
            (x0, x1), _ = tl.plot.getViewBox().viewRange()
            idx = np.nonzero((b >= x0) & (b <= x1))[0]
            if len(idx) > MAX_LINES:
                idx = idx[:0]
        pool = self._lines + self._spare
        while len(pool) < len(idx):
            pool.append(self._new_line())
        for ln, i in zip(pool, idx):
            if ln.beat != int(i):
                ln.beat = int(i)
                ln.setToolTip(i18n.tr("Beat {beat}: drag to move it", beat=int(i) + 1))
            if ln.value() != float(b[i]):
                ln.setValue(float(b[i]))
            ln.show()
        for ln in pool[len(idx):]:
            ln.hide()
        self._lines, self._spare = pool[:len(idx)], pool[len(idx):]

    def _new_line(self):
        if self._pens is None:
            self._pens = pg.mkPen(BEAT_PEN, width=1), pg.mkPen(QColor(255, 255, 255, 220), width=2)
        ln = pg.InfiniteLine(pos=0.0, angle=90, movable=True, pen=self._pens[0], hoverPen=self._pens[1])
        ln.beat = -1
        ln.setZValue(5)
        ln.sigPositionChangeFinished.connect(lambda line: self._line_moved(line.beat, line))
        self.timeline.plot.addItem(ln)
        return ln

    def _line_moved(self, beat: int, line) -> None:
        t = float(line.value())
        b = self.beats()
        if beat < len(b) and abs(t - b[beat]) > 1e-4:
            if not self.move_beat(beat, t):
                QTimer.singleShot(0, self.refresh_lines)  # back where it is

    def _ask_tempo_from_bar(self) -> None:
        sel = getattr(self.model, "selection", None)
        sel = sel() if callable(sel) else sel
        bar = int(min(sel)) if sel else 0
        song = self.model.song
        if song is None:
            return
        bpm, ok = QInputDialog.getDouble(None, i18n.tr("Tempo from bar"),
                                         i18n.tr("Tempo from bar {bar} on (BPM):", bar=bar + 1),
                                         float(song.tempo), 20.0, 400.0, 2)
        if ok:
            self.tempo_from_bar(bar, bpm)

    def _make_actions(self) -> list:
        def act(text, slot, keys=None):
            a = QAction(text, self)
            a.triggered.connect(lambda *_: slot())
            if keys:
                a.setShortcut(QKeySequence(keys))
                a.setShortcutContext(Qt.WindowShortcut)
            return a

        return [
            act(i18n.tr("&Tap Tempo"), self.tap, "T"),
            act(i18n.tr("Finish Ta&pping"), self.finish_taps, "Shift+T"),
            act(i18n.tr("&Insert Beat at Play Head"), self.insert_beat, "Shift+I"),
            act(i18n.tr("&Delete Beat at Play Head"), self.delete_beat, "Shift+Del"),
            act(i18n.tr("Tempo from Selected &Bar…"), self._ask_tempo_from_bar),
            act(i18n.tr("&Halve Tempo"), lambda: self.scale(0.5)),
            act(i18n.tr("D&ouble Tempo"), lambda: self.scale(2.0)),
        ]
