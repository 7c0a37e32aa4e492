"""The candidate panel: six looping previews of the selected bar's candidates.

Each preview shows its candidate fitted onto the selected bar's beats, all six
on one clock so they move in time with each other (and with the bar's music:
one loop is exactly the bar). A "Good" toggle per candidate, a click selects
one, Search asks for the next page from the feedback, Set assigns the selected
candidate. The panel only emits requests; the window turns them into commands.
"""
from __future__ import annotations

import re
from pathlib import PurePath
from typing import Optional

from PySide6.QtCore import QElapsedTimer, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QFrame,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from ..models.project import ProjectModel

ROWS, COLS = 2, 3
PREVIEW_FPS = 30
PREVIEW_MIN_W, PREVIEW_MIN_H = 72, 60  # small windows: the previews shrink, Search and Set stay in view
COMPACT_CELL_WIDTH = 170  # narrower cells show the Good star without its word
MIRRORED = "⇋"  # the mark of a mirrored copy in a candidate's label
GOOD_COLOR = "#ffc83d"
GOOD_STYLE = (f"#good:checked {{ background: {GOOD_COLOR}; color: #1d1d1d; font-weight: bold; "
              f"border: 1px solid #b58900; border-radius: 3px; padding: 2px 6px; }}")


def take_short_names(paths) -> dict[str, str]:
    """Each take's short name: its file name without extension, less the words
    every take of its folder shares at the start or the end, numbers excepted
    (``60_01_scaled`` and ``61_01_scaled`` are ``60_01`` and ``61_01``), so what
    tells takes apart is what stays in view."""
    by_folder: dict[str, list[str]] = {}
    for p in paths:
        by_folder.setdefault(str(PurePath(str(p)).parent), []).append(str(p))
    out = {}
    for folder, members in by_folder.items():
        words = [re.split(r"([_\- ])", PurePath(m).stem) for m in members]
        lead = trail = 0
        if len(members) > 1:
            shortest = min(len(w) for w in words)
            # shared words, and never a number (a take's number is what names it: 60_01, 61_01)
            while lead < shortest - 1 and len({tuple(w[:lead + 2]) for w in words}) == 1 \
                    and not any(ch.isdigit() for ch in words[0][lead]):
                lead += 2  # a word and its separator
            while trail < shortest - lead - 1 and len({tuple(w[len(w) - trail - 2:]) for w in words}) == 1 \
                    and not any(ch.isdigit() for ch in words[0][len(words[0]) - trail - 1]):
                trail += 2
        for m, w in zip(members, words):
            core = "".join(w[lead: len(w) - trail if trail else None]).strip("_- ")
            out[m] = core or PurePath(m).stem
    return out


def candidate_labels(library, seg_ids) -> list[tuple[str, str, str]]:
    """``(name, tag, tooltip)`` per segment: the take's short name (its file name
    without extension; with its folder when two takes on the page share a name),
    the tag `` #index`` plus `` ⇋`` for a mirrored copy (never elided), and a
    tooltip with the full name, the source file and the frames."""
    segs = []
    for sid in seg_ids:
        try:
            segs.append(library.segment(int(sid)))
        except Exception:
            segs.append(None)
    short = take_short_names([t.path for t in getattr(library, "takes", [])])
    stems = [short.get(str(s.source_path), PurePath(str(s.source_path)).stem) if s is not None else "" for s in segs]
    out = []
    for s, sid, stem in zip(segs, seg_ids, stems):
        if s is None:
            out.append((str(sid), "", str(sid)))
            continue
        path = PurePath(str(s.source_path))
        name = stem
        if stems.count(stem) > 1 and any(o is not None and PurePath(str(o.source_path)) != path
                                         for o, st in zip(segs, stems) if st == stem):
            name = f"{path.parent.name}/{stem}"
        tag = f" #{s.index}" + (f" {MIRRORED}" if s.mirrored else "")
        full = f"{path.stem}, move {s.index}" + (" (mirrored)" if s.mirrored else "")
        tooltip = f"{full}\n{s.source_path}\nframes {s.start_frame}–{s.end_frame}"
        out.append((name, tag, tooltip))
    return out


class _NameLabel(QLabel):
    """A candidate's name: the take elided from its start, the tag (`` #3 ⇋``) always whole."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._name, self._tag = "", ""
        self.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Preferred)

    def set_parts(self, name: str, tag: str):
        self._name, self._tag = name, tag
        self._elide()

    def full_text(self) -> str:
        return self._name + self._tag

    def _elide(self):
        fm = self.fontMetrics()
        room = max(12, self.width() - fm.horizontalAdvance(self._tag) - 2)
        self.setText(fm.elidedText(self._name, Qt.ElideLeft, room) + self._tag)

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._elide()


class _Cell(QFrame):
    clicked = Signal(int)  # cell index

    def __init__(self, index: int, view_factory, parent=None):
        super().__init__(parent)
        self.index = index
        self.seg_id: Optional[int] = None
        self.key = None  # (segment, bar, grid) the view's motion was fitted for
        self.setObjectName(f"candidateCell{index}")
        self.setFrameShape(QFrame.StyledPanel)
        self.setLineWidth(2)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(3, 3, 3, 3)
        lay.setSpacing(2)
        self.view = view_factory(self)
        self.view.setMinimumSize(PREVIEW_MIN_W, PREVIEW_MIN_H)
        self.view.setSizePolicy(QSizePolicy.Expanding, QSizePolicy.Expanding)
        if hasattr(self.view, "clicked"):
            self.view.clicked.connect(lambda: self.clicked.emit(self.index))
        lay.addWidget(self.view, 1)
        row = QHBoxLayout()
        self.label = _NameLabel(self)
        self.good = QPushButton(self.tr("☆ Good"), self)
        self.good.setCheckable(True)
        self.good.setObjectName(f"goodButton{index}")
        self.good.setStyleSheet(GOOD_STYLE.replace("#good", f"#goodButton{index}"))
        # the text and style change with the state; the width must not (a narrow cell shows the star alone)
        self._compact = False
        self._fit_good()
        self.good.toggled.connect(lambda on: self.good.setText(self._good_text(on)))
        self.good.setFocusPolicy(Qt.TabFocus)  # a click must not steal Space (play/pause)
        self.good.setToolTip(self.tr("Mark this move as one you like; Search then finds more like it"))
        row.addWidget(self.label, 1)
        row.addWidget(self.good)
        lay.addLayout(row)
        self.set_selected(False)

    def mousePressEvent(self, ev):
        if ev.button() == Qt.LeftButton:
            self.clicked.emit(self.index)
        super().mousePressEvent(ev)

    def set_name(self, name: str, tag: str = "", tooltip: str = ""):
        """``name`` (the take) is elided from its start; ``tag`` (move number, ⇋) never."""
        self.label.set_parts(name, tag)
        self.label.setToolTip(tooltip or (name + tag))
        self.view.setToolTip(tooltip or (name + tag))

    def full_label(self) -> str:
        return self.label.full_text()

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        compact = self.width() < COMPACT_CELL_WIDTH
        if compact != self._compact:
            self._compact = compact
            self._fit_good()

    def _good_text(self, on: bool) -> str:
        if self._compact:
            return "★" if on else "☆"
        return self.tr("★ Good") if on else self.tr("☆ Good")

    def _fit_good(self):
        widest = self._good_text(True)
        self.good.setFixedWidth(self.good.fontMetrics().horizontalAdvance(widest) + (28 if not self._compact else 22))
        self.good.setText(self._good_text(self.good.isChecked()))

    def set_good(self, on: bool):
        """The marked state, unmistakable: a filled star, the accent colour and the word."""
        self.good.setChecked(on)
        self.good.setText(self._good_text(on))

    def set_selected(self, on: bool):
        if hasattr(self.view, "set_highlight"):
            self.view.set_highlight(on)
        self.setStyleSheet(
            f"#candidateCell{self.index} {{ border: 2px solid {'#ffd24a' if on else '#444'}; border-radius: 3px; }}"
        )


class _ElidedLabel(QLabel):
    """One line that never wraps or widens its parent: the end is elided, the whole text is the tooltip."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._full = ""
        self.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Fixed)
        self.setMinimumWidth(40)

    def setText(self, text: str):
        self._full = text or ""
        self.setToolTip(self._full)
        self._elide()

    def text(self) -> str:
        return self._full

    def shown_text(self) -> str:
        return super().text()

    def _elide(self):
        super().setText(self.fontMetrics().elidedText(self._full, Qt.ElideRight, max(20, self.width())))

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._elide()


class CandidatePanel(QWidget):
    markRequested = Signal(int, bool)  # segment id, good
    searchRequested = Signal()
    setRequested = Signal()
    errorOccurred = Signal(str)
    pageNeeded = Signal(int)  # a bar's first page must be derived (in the background)

    def __init__(self, model: ProjectModel, parent=None, view_factory=None):
        super().__init__(parent)
        self.model = model
        self.setObjectName("CandidatePanel")
        if view_factory is None:
            from .skeleton_view import SkeletonView

            def view_factory(parent):
                return SkeletonView(mode="preview", parent=parent)

        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        self.title = _ElidedLabel(self)
        self.title.setObjectName("candidateTitle")
        outer.addWidget(self.title)
        grid = QGridLayout()
        grid.setSpacing(4)
        self.cells: list[_Cell] = []
        for i in range(ROWS * COLS):
            cell = _Cell(i, view_factory, self)
            cell.clicked.connect(self._cell_clicked)
            cell.good.toggled.connect(lambda on, i=i: self._good_toggled(i, on))
            grid.addWidget(cell, i // COLS, i % COLS)
            self.cells.append(cell)
        outer.addLayout(grid, 1)
        buttons = QHBoxLayout()
        self.search_button = QPushButton(self.tr("Search"), self)
        self.search_button.setObjectName("searchButton")
        self.search_button.setToolTip(self.tr("Show six new candidates, chosen from the ones you marked good"))
        self.set_button = QPushButton(self.tr("Set"), self)
        self.set_button.setObjectName("setButton")
        self.set_button.setToolTip(self.tr("Assign the selected candidate to the selected bar and lock it"))
        for b in (self.search_button, self.set_button):
            b.setFocusPolicy(Qt.TabFocus)
        self.search_button.clicked.connect(self.searchRequested)
        self.set_button.clicked.connect(self.setRequested)
        buttons.addWidget(self.search_button)
        buttons.addWidget(self.set_button)
        outer.addLayout(buttons)

        self._updating = False
        self._waiting = ""  # what the window is preparing ("Preparing the demo…"), shown instead of the advice
        # While the song plays, the previews follow its clock, so a bar's
        # candidates move in time with that bar's music when it is heard.
        self.music_clock = None  # callable -> seconds, or None when not playing
        self._bar: Optional[int] = None
        self._loop = 1.0
        self.clock = QElapsedTimer()
        self.clock.start()
        self.timer = QTimer(self)
        self.timer.setInterval(int(1000 / PREVIEW_FPS))
        self.timer.timeout.connect(self._tick)

        model.selectionChanged.connect(self.refresh)
        model.sessionChanged.connect(lambda bar: self.refresh() if bar == self.model.selected_bar else None)
        model.pageReady.connect(lambda bar: self.refresh() if bar == self.model.selected_bar else None)
        model.libraryChanged.connect(self.refresh)
        model.barsChanged.connect(self.refresh)
        model.songChanged.connect(self.refresh)
        model.settingsChanged.connect(self.refresh)
        self.refresh()

    # ------------------------------------------------------------------ model -> view
    def set_waiting(self, text: str = ""):
        """Say what is being prepared (until ``set_waiting("")``), instead of advice
        that would contradict it ("Open a song to start." while the demo loads)."""
        self._waiting = text or ""
        self.refresh()

    def refresh(self):
        model = self.model
        bar = model.selected_bar
        ready = model.ready and bar is not None
        page: list[int] = []
        marks: list[int] = []
        pending = False
        if ready:
            cached = model.cached_page(bar)
            if cached is None:
                pending = True  # a large library takes a moment: ask for it, show it when it comes
                self.pageNeeded.emit(bar)
            else:
                page, marks = cached, model.marks(bar)
        self._updating = True
        try:
            new_bar = bar if ready else None
            if new_bar != self._bar:
                self.clock.restart()
            self._bar = new_bar
            if ready:
                start, end = model.bar_time(bar)
                self._loop = max(end - start, 1e-3)
                entry = model.session_entry(bar)
                k = int(entry["session"].get("k", 0)) if entry else 0
                sel = model.selection()
                where = self.tr("Bar %1").replace("%1", str(bar + 1))
                if sel is not None and sel[0] != sel[1]:
                    where = self.tr("Bars %1–%2").replace("%1", str(min(sel) + 1)).replace("%2", str(max(sel) + 1))
                text = (where + "  ·  " + (self.tr("first page") if k == 0 else self.tr("search %1").replace("%1", str(k)))
                        + "  ·  " + self.tr("%1 marked good").replace("%1", str(len(marks))))
                st = model.bar(bar)
                if st.segment is not None:
                    how = self.tr("locked") if st.locked else (self.tr("generated") if st.origin == "generated" else self.tr("set"))
                    text += "  ·  " + self.tr("now: %1 (%2)").replace("%1", model.describe_segment(st.segment)).replace("%2", how)
                if pending:
                    text = where + "  ·  " + self.tr("finding candidates…")
                self.title.setText(text)
            elif self._waiting:
                self.title.setText(self._waiting)
            elif model.song is None:
                self.title.setText(self.tr("Open a song to start."))
            elif model.library is None or len(model.library) == 0:
                self.title.setText(self.tr("Import a BVH folder to get candidate moves."))
            else:
                self.title.setText(self.tr("Click a bar on the timeline to see candidates."))
            labels = candidate_labels(model.library, page) if page else []
            for i, cell in enumerate(self.cells):
                seg = page[i] if i < len(page) else None
                cell.seg_id = seg
                key = (seg, bar, tuple(sorted(model.grid.items())), id(model.library), id(model.song))
                if key != cell.key:
                    cell.key = key
                    motion = None
                    if seg is not None:
                        try:
                            motion = model.fitted_candidate(seg, bar)
                        except Exception as err:
                            self.errorOccurred.emit(str(err))
                    cell.view.set_motion(motion)
                    if motion is not None:
                        cell.view.set_loop(0.0, self._loop)
                cell.set_name(*(labels[i] if seg is not None else ("", "", "")))
                cell.good.setEnabled(seg is not None)
                cell.set_good(seg is not None and seg in marks)
                cell.set_selected(seg is not None and seg == model.selected_candidate)
            self.search_button.setEnabled(ready and bool(page))
            self.set_button.setEnabled(self.can_set())
        finally:
            self._updating = False
        if ready and page:
            self._tick()
            if not self.timer.isActive():
                self.timer.start()
        else:
            self.timer.stop()

    def can_set(self) -> bool:
        """Set applies the selected candidate to the selected bar: only when that
        candidate is one of the six shown (the toolbar's Set asks the same)."""
        m = self.model
        bar = m.selected_bar
        if not m.ready or bar is None or m.selected_candidate is None:
            return False
        page = m.cached_page(bar)
        return page is not None and m.selected_candidate in page

    def _tick(self):
        pos = self.music_clock() if self.music_clock is not None else None
        if pos is not None and self._bar is not None:
            t = (float(pos) - self.model.bar_time(self._bar)[0]) % self._loop
        else:
            t = (self.clock.elapsed() / 1000.0) % self._loop
        for cell in self.cells:
            if cell.seg_id is not None:
                cell.view.set_time(t)

    # ------------------------------------------------------------------ gestures
    def _cell_clicked(self, i: int):
        seg = self.cells[i].seg_id
        if seg is not None:
            self.model.set_selected_candidate(seg)

    def _good_toggled(self, i: int, on: bool):
        if self._updating:
            return
        seg = self.cells[i].seg_id
        if seg is not None:
            self.markRequested.emit(seg, on)

    def page_ids(self) -> list[Optional[int]]:
        return [c.seg_id for c in self.cells]

