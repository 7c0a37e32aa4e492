"""The beat grid beat by beat on the timeline: drag a beat, insert/delete one, tempo from a bar,
halve/double, tap tempo.

``BeatGridEditor(model, push, timeline, position)`` puts a thin draggable line on
every beat of the timeline (``timeline.plot``, one :class:`BeatLines` item) and offers ``actions`` for a menu;
every edit becomes one undoable command (``app.commands.beat_grid``) saved in the
project. ``position()`` gives the play head's time (s): Insert, Delete and Tap
act there. Tap: press T in time with the music; after ``MIN_TAPS`` taps and a
pause of ``TAP_PAUSE_S`` (or Finish Tapping) the grid follows the taps' tempo and phase.
While tapping, the count and the tempo so far show on the timeline (``readout``)
and go out as ``tapping(text)`` (the window's status bar); then the result.
The lines are drawn for the visible part of the song only (a long song at full
zoom would need thousands).
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QLineF, QObject, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QColor, QKeySequence, QPainterPath
from PySide6.QtWidgets import QInputDialog, QLabel

from engine.music.beat_grid import MIN_TAPS

from .. import i18n
from ..commands.beat_grid import try_grid_edit
from ..models.project import tap_bpm

TAP_PAUSE_S = 2.0  # a pause this long ends a run of taps
TAP_RESULT_MS = 4000  # the tapped tempo stays on the timeline this long
MAX_LINES = 400  # beat lines drawn at most (zoom in to drag beats of a long song)
MIN_BEAT_PX = 6.0  # closer than this the lines are a grey comb over the waveform, and none can be grabbed
BEAT_PEN = QColor(255, 255, 255, 90)


class BeatLines(pg.GraphicsObject):
    """The beat lines in view, painted in one call; drag one to move that beat.

    ``set_beats(index, times)``: the beats to draw (their numbers in the song's
    grid and their times). A press within ``GRAB_PX`` of a line takes it; the
    line follows the drag and on release ``moved(beat, time)`` is called. Presses
    and drags anywhere else go on to the timeline (scrub, pan), as they did past
    the old per-beat lines.
    """

    GRAB_PX = 4.0

    def __init__(self, moved: Callable[[int, float], None]):
        super().__init__()
        self.moved = moved
        self.index = np.zeros(0, dtype=int)
        self.times = np.zeros(0)
        self._hover: Optional[int] = None  # position in ``times``
        self._drag: Optional[tuple[int, float]] = None  # (position in ``times``, time it is dragged to)
        self._pen = pg.mkPen(BEAT_PEN, width=1)
        self._hover_pen = pg.mkPen(QColor(255, 255, 255, 220), width=2)
        self.setZValue(5)
        self.setAcceptHoverEvents(True)

    def set_beats(self, index: np.ndarray, times: np.ndarray) -> None:
        index, times = np.asarray(index, dtype=int), np.asarray(times, dtype=np.float64)
        if self._drag is not None:
            return  # the line in hand stays; the edit its release makes brings the new grid
        if np.array_equal(index, self.index) and np.array_equal(times, self.times):
            return
        self.prepareGeometryChange()
        self.index, self.times = index, times
        self._hover = None
        self.update()

    def _span(self) -> tuple[float, float]:
        vb = self.getViewBox()
        if vb is None:
            return -1.0, 1.0
        y0, y1 = vb.viewRange()[1]
        return float(y0), float(y1)

    def boundingRect(self) -> QRectF:
        if not len(self.times):
            return QRectF()
        y0, y1 = self._span()
        x0, x1 = float(self.times[0]), float(self.times[-1])
        if self._drag is not None:
            x0, x1 = min(x0, self._drag[1]), max(x1, self._drag[1])
        pad = (self.pixelWidth() or 0.0) * self.GRAB_PX
        return QRectF(x0 - pad, y0, x1 - x0 + 2 * pad, y1 - y0)

    def shape(self) -> QPainterPath:
        """Thin strips around the lines: only there does the item take the mouse."""
        path = QPainterPath()
        y0, y1 = self._span()
        pad = (self.pixelWidth() or 0.0) * self.GRAB_PX
        for x in self.times:
            path.addRect(QRectF(float(x) - pad, y0, 2 * pad, y1 - y0))
        return path

    def paint(self, painter, *args) -> None:
        y0, y1 = self._span()
        xs = self.times.copy()
        special = None
        if self._drag is not None:
            special = self._drag[0]
            xs[special] = self._drag[1]
        elif self._hover is not None:
            special = self._hover
        painter.setPen(self._pen)
        painter.drawLines([QLineF(float(x), y0, float(x), y1) for k, x in enumerate(xs) if k != special])
        if special is not None:
            painter.setPen(self._hover_pen)
            painter.drawLine(QLineF(float(xs[special]), y0, float(xs[special]), y1))

    def line_near(self, x: float) -> Optional[int]:
        """Position in ``times`` of the line within ``GRAB_PX`` of ``x``, if any."""
        if not len(self.times):
            return None
        k = int(np.argmin(np.abs(self.times - x)))
        return k if abs(self.times[k] - x) <= (self.pixelWidth() or 0.0) * self.GRAB_PX else None

    def hoverEvent(self, ev) -> None:
        k = None if ev.isExit() else self.line_near(ev.pos().x())
        if k is not None:
            ev.acceptDrags(Qt.LeftButton)
            if k != self._hover:
                self.setToolTip(i18n.tr("Beat {beat}: drag to move it", beat=int(self.index[k]) + 1))
        elif self._hover is not None:
            self.setToolTip("")
        if k != self._hover:
            self._hover = k
            self.update()

    def mouseDragEvent(self, ev) -> None:
        if ev.button() != Qt.LeftButton:
            ev.ignore()
            return
        if ev.isStart():
            k = self.line_near(ev.buttonDownPos().x())
            if k is None:
                ev.ignore()
                return
            self._drag = (k, float(self.times[k]))
        if self._drag is None:
            ev.ignore()
            return
        ev.accept()
        self.prepareGeometryChange()
        self._drag = (self._drag[0], float(ev.pos().x()))
        self.update()
        if ev.isFinish():
            k, t = self._drag
            self._drag = None
            self.moved(int(self.index[k]), t)


class BeatGridEditor(QObject):
    tapsChanged = Signal(int)  # taps so far in the current run
    tapping = Signal(str)  # the taps so far, or the tempo they gave, in words (the status bar)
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
        self._said = None  # what the readout says, as a function (said again after a language switch)
        self.actions = self._make_actions()
        self.readout = None
        if timeline is not None:
            self.readout = QLabel(timeline.plot)
            self.readout.setObjectName("tapReadout")
            self.readout.setStyleSheet("QLabel#tapReadout { background: rgba(20, 20, 24, 210); color: #ffd24a; "
                                       "border: 1px solid #ffd24a; border-radius: 4px; padding: 4px 8px; "
                                       "font-weight: bold; }")
            self.readout.hide()
            self._readout_timer = QTimer(self)
            self._readout_timer.setSingleShot(True)
            self._readout_timer.timeout.connect(self._end_readout)
            self.lines = BeatLines(self._line_moved)
            timeline.plot.addItem(self.lines)
            # a new song, a rejected edit, a scroll or zoom (every frame while the play head is
            # followed): the lines are moved once the event loop is free, once for them all
            self._refresh_timer = QTimer(self)
            self._refresh_timer.setSingleShot(True)
            self._refresh_timer.timeout.connect(self.refresh_lines)
            model.songChanged.connect(self._refresh_timer.start)
            model.gridRejected.connect(lambda *_: self._refresh_timer.start())
            timeline.plot.getViewBox().sigXRangeChanged.connect(lambda *_: self._refresh_timer.start())
            timeline.plot.getViewBox().sigResized.connect(lambda *_: self._refresh_timer.start())  # lines per pixel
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
        if self.model.song is None:
            return 0
        t = float(self.position() if t is None else t)
        if self._taps and (t - self._taps[-1] > TAP_PAUSE_S or t <= self._taps[-1]):
            self._taps = []
        self._taps.append(t)
        self._tap_timer.start(int(TAP_PAUSE_S * 1000))
        taps = list(self._taps)
        self._say(lambda: tap_progress_text(taps), None)
        self.tapsChanged.emit(len(self._taps))
        return len(self._taps)

    def finish_taps(self) -> bool:
        """End the run of taps: with ``MIN_TAPS`` or more, the grid follows them (one command)."""
        self._tap_timer.stop()
        taps, self._taps = self._taps, []
        self.tapsChanged.emit(0)
        if len(taps) < MIN_TAPS:
            self._end_readout()
            if taps:
                self.editFailed.emit(i18n.tr("Tap at least {needed} beats in time with the music (you tapped {count}).",
                                             needed=MIN_TAPS, count=len(taps)))
            return False
        if not self._edit({"op": "taps", "times": taps}):
            self._end_readout()
            return False
        bpm, bars = tap_bpm(taps), self.model.n_bars
        self._say(lambda: i18n.tr("Tap tempo: {bpm} BPM from {count} taps · {bars} bars", bpm=f"{bpm:.1f}",
                                  count=len(taps), bars=bars), TAP_RESULT_MS)
        return True

    def tap_text(self) -> str:
        """What the readout says now ("" when it is hidden)."""
        return self._said() if self._said is not None else ""

    def _say(self, text: Callable[[], str], ms: Optional[int]) -> None:
        """Show ``text()`` on the timeline (for ``ms``, else until the taps end) and in ``tapping``."""
        self._said = text
        self._show_readout()
        if self.readout is not None:
            if ms is None:
                self._readout_timer.stop()
            else:
                self._readout_timer.start(ms)

    def _show_readout(self) -> None:
        if self._said is None:
            return
        text = self._said()
        if self.readout is not None:
            self.readout.setText(text)
            self.readout.adjustSize()
            self.readout.move(12, 8)
            self.readout.raise_()
            self.readout.show()
        self.tapping.emit(text)

    def _end_readout(self) -> None:
        self._said = None
        if self.readout is not None:
            self._readout_timer.stop()
            self.readout.hide()

    # ------------------------------------------------------------------ the view
    def refresh_lines(self) -> None:
        """The visible beats' lines (``self.lines``, one item for them all).

        Called on every change of the view (a scroll, the play head followed), so
        it only hands the item the beats in view: one pyqtgraph line per beat cost
        a start 0.2 s to make and every frame of a followed play head to move."""
        tl = self.timeline
        if tl is None:
            return
        b = self.beats()
        idx = np.zeros(0, dtype=int)
        if len(b):
            (x0, x1), _ = tl.plot.getViewBox().viewRange()
            idx = np.nonzero((b >= x0) & (b <= x1))[0]
            px_per_s = tl.plot.getViewBox().width() / max(x1 - x0, 1e-9)
            gap = float(np.median(np.diff(b))) if len(b) > 1 else 1.0
            if len(idx) > MAX_LINES or gap * px_per_s < MIN_BEAT_PX:
                idx = idx[:0]  # a comb too dense to see or to grab one line of: zoom in to drag a beat
        self.lines.set_beats(idx, b[idx])

    def _line_moved(self, beat: int, t: float) -> None:
        b = self.beats()
        if beat < len(b) and abs(t - b[beat]) > 1e-4:
            if not self.move_beat(beat, t):
                QTimer.singleShot(0, self.refresh_lines)  # back where it is
        else:
            self.refresh_lines()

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
        texts = i18n.Texts(self)  # the words again after a language switch
        texts.add(self._show_readout)

        def act(text, slot, keys=None):
            a = QAction(self)
            texts.add(a.setText, text)
            a.triggered.connect(lambda *_: slot())
            if keys:
                a.setShortcut(QKeySequence(keys))
                a.setShortcutContext(Qt.WindowShortcut)
            return a

        return [
            act(lambda: i18n.tr("&Tap Tempo"), self.tap, "T"),
            act(lambda: i18n.tr("Finish Ta&pping"), self.finish_taps, "Shift+T"),
            act(lambda: i18n.tr("&Insert Beat at Play Head"), self.insert_beat, "Shift+I"),
            act(lambda: i18n.tr("&Delete Beat at Play Head"), self.delete_beat, "Shift+Del"),
            act(lambda: i18n.tr("Tempo from Selected &Bar…"), self._ask_tempo_from_bar),
            act(lambda: i18n.tr("&Halve Tempo"), lambda: self.scale(0.5)),
            act(lambda: i18n.tr("D&ouble Tempo"), lambda: self.scale(2.0)),
        ]


def tap_progress_text(taps) -> str:
    """The readout while tapping: the taps so far, the tempo they give, what is left to do."""
    count, bpm = len(taps), tap_bpm(taps)
    if bpm is None:
        return i18n.tr("Tap tempo: {count} of {needed} taps · keep tapping on the beat", count=count, needed=MIN_TAPS)
    if count < MIN_TAPS:
        return i18n.tr("Tap tempo: {count} of {needed} taps · {bpm} BPM", count=count, needed=MIN_TAPS,
                       bpm=f"{bpm:.1f}")
    return i18n.tr("Tap tempo: {count} taps · {bpm} BPM · pause or press Shift+T to apply", count=count,
                   bpm=f"{bpm:.1f}")
