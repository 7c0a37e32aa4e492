"""The candidate panel: six looping previews of the selected bar's candidates.

Each preview shows its candidate fitted onto the selected bar's beats, all six
on one clock so they move in time with each other (and with the bar's music:
one loop is exactly the bar). A "Good" toggle per candidate, a click selects
one, Search asks for the next page from the feedback, Set assigns the selected
candidate. The panel only emits requests; the window turns them into commands.
"""
from __future__ import annotations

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

from ..models.project import DEFAULT_SETTINGS, ProjectModel
from .. import i18n
from .. import engine_text
from .. import wording
from .filter_line import FilterLine, empty_page_text
from ..wording import MIRRORED, take_short_names  # noqa: F401  (the cards' names; tests import it from here)

ROWS, COLS = 2, 3
PREVIEW_FPS = 30
PREVIEW_MIN_W, PREVIEW_MIN_H = 72, 60  # small windows: the previews shrink, Search and Set stay in view
COMPACT_CELL_WIDTH = 170  # narrower cells show the Good star without its word
TINY_CELL_WIDTH = 112  # narrower still, the body-part toggle steps aside (the mark keeps its part)
SMALL_BUTTON_PAD = 12  # ≈, ✕ and a lone ☆: the glyph and this much room
GOOD_COLOR = "#ffc83d"
BAD_STYLE = ("#bad:checked { background: #c0392b; color: white; font-weight: bold; "
             "border: 1px solid #7b241c; border-radius: 3px; }")
PART_ORDER = ("whole", "upper", "lower")  # the part toggle's cycle (engine.library.features.BODY_PARTS)
PART_STYLE = ("#part[part=\"upper\"], #part[part=\"lower\"] { background: #2f6f9f; color: white; "
              "border: 1px solid #1d4b6d; border-radius: 3px; }")
GOOD_STYLE = (f"#good:checked {{ background: {GOOD_COLOR}; color: #1d1d1d; font-weight: bold; "
              f"border: 1px solid #b58900; border-radius: 3px; padding: 2px 6px; }}")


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
    stems = [wording.take_name(library, s.source_path) if s is not None else "" for s in segs]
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
        if s.mirrored:
            full = i18n.tr("{take}, move {index} (mirrored)", take=path.stem, index=s.index)
        else:
            full = i18n.tr("{take}, move {index}", take=path.stem, index=s.index)
        frames = i18n.tr("frames {first}–{last}", first=s.start_frame, last=s.end_frame)
        tooltip = f"{full}\n{s.source_path}\n{frames}"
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
        # the tag never yields: it is what tells a move and its mirrored twin apart
        self.setMinimumWidth(fm.horizontalAdvance(self._tag.strip()) + 4)
        room = self.width() - fm.horizontalAdvance(self._tag) - 2
        name = fm.elidedText(self._name, Qt.ElideLeft, room) if room >= fm.horizontalAdvance("…") else ""
        if name == "…":  # an ellipsis alone says nothing
            name = ""
        self.setText(name + self._tag if name else self._tag.strip())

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
        self._shown_name = None  # set_name's arguments last shown
        self._selected = None  # set_selected's last state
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
        self.good = QPushButton(self)
        self.good.setCheckable(True)
        self.good.setObjectName(f"goodButton{index}")
        self.good.setStyleSheet(GOOD_STYLE.replace("#good", f"#goodButton{index}"))
        # the text and style change with the state; the width must not (a narrow cell shows the star alone)
        self._compact = False
        self._fit_good()
        self.good.toggled.connect(lambda on: self.good.setText(self._good_text(on)))
        self.good.setFocusPolicy(Qt.TabFocus)  # a click must not steal Space (play/pause)
        self.texts = i18n.Texts(self)
        self.texts.add(self.good.setToolTip, lambda: i18n.tr("Mark this move as one you like; Search then finds more like it"))
        self.texts.add(self._fit_good)  # the word's width differs from one language to another
        # "Not like this" (pushes the next pages away from this move) and
        # "More like this" (a Search with this move as the only Good mark).
        self.bad = QPushButton("✕", self)
        self.bad.setCheckable(True)
        self.bad.setObjectName(f"notLikeButton{index}")
        self.bad.setStyleSheet(BAD_STYLE.replace("#bad", f"#notLikeButton{index}"))
        self.bad.setFixedWidth(self.bad.fontMetrics().horizontalAdvance("✕") + SMALL_BUTTON_PAD)
        self.texts.add(self.bad.setToolTip, lambda: i18n.tr("Not like this: Search then shows fewer moves like this one"))
        self.more = QPushButton("≈", self)
        self.more.setObjectName(f"moreLikeButton{index}")
        self.more.setFixedWidth(self.more.fontMetrics().horizontalAdvance("≈") + SMALL_BUTTON_PAD)
        self.texts.add(self.more.setToolTip, lambda: i18n.tr("More like this: six moves like this one, now"))
        # The body part the mark is on: a click goes whole body -> arms and upper body -> legs and hips.
        self.part = QPushButton(self)
        self.part.setObjectName(f"partButton{index}")
        self.part.setStyleSheet(PART_STYLE.replace("#part", f"#partButton{index}"))
        self.part_name = "whole"
        self.texts.add(self.set_part)  # the words and their width, again after a language switch
        self.texts.add(self.part.setToolTip, lambda: i18n.tr(
            "Which part of this move your Good or ✕ mark is about: the whole body, the arms and upper body, "
            "or the legs and hips. Click to change."))
        for b in (self.bad, self.more, self.part):
            b.setFocusPolicy(Qt.TabFocus)
        # The name on a row of its own (never crowded by the buttons), then the
        # reason, elided, with the three buttons small at its right.
        lay.addWidget(self.label)
        self.reason = _ElidedLabel(self)
        self.reason.setObjectName(f"reasonLabel{index}")
        self.reason.setStyleSheet("color: #9a9a9a; font-size: 10px;")
        self.reason.setMinimumWidth(0)
        row.setSpacing(2)
        row.addWidget(self.reason, 1)
        row.addWidget(self.part)
        row.addWidget(self.more)
        row.addWidget(self.bad)
        row.addWidget(self.good)
        lay.addLayout(row)
        self.set_selected(False)

    def mousePressEvent(self, ev):
        if ev.button() == Qt.LeftButton:
            self.clicked.emit(self.index)
        super().mousePressEvent(ev)

    def set_name(self, name: str, tag: str = "", tooltip: str = ""):
        """``name`` (the take) is elided from its start; ``tag`` (move number, ⇋) never."""
        if (name, tag, tooltip) == self._shown_name:
            return  # every refresh asks; eliding and tooltips cost a few ms a cell
        self._shown_name = (name, tag, tooltip)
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
            self.set_part()
        self.part.setVisible(self.width() >= TINY_CELL_WIDTH)

    def _good_text(self, on: bool) -> str:
        if self._compact:
            return "★" if on else "☆"
        return i18n.tr("★ Good") if on else i18n.tr("☆ Good")

    def _fit_good(self):
        widest = self._good_text(True)
        self.good.setFixedWidth(self.good.fontMetrics().horizontalAdvance(widest) + (28 if not self._compact else SMALL_BUTTON_PAD))
        self.good.setText(self._good_text(self.good.isChecked()))

    def set_good(self, on: bool):
        """The marked state, unmistakable: a filled star, the accent colour and the word."""
        self.good.setChecked(on)
        self.good.setText(self._good_text(on))

    @staticmethod
    def part_text(part: str, compact: bool = False) -> str:
        """The toggle's word; in a narrow cell an arrow (↕ whole, ↑ upper body, ↓ legs; the tooltip says)."""
        if compact:
            return {"upper": "↑", "lower": "↓"}.get(part, "↕")
        return {"upper": i18n.tr("Upper"), "lower": i18n.tr("Legs")}.get(part, i18n.tr("Whole"))

    def set_part(self, part: Optional[str] = None):
        """Show the body part the candidate's mark is on (None: the one shown, in the current language)."""
        part = self.part_name if part is None else part
        self.part_name = part
        fm = self.part.fontMetrics()
        c = self._compact
        self.part.setFixedWidth(max(fm.horizontalAdvance(self.part_text(p, c)) for p in PART_ORDER) + SMALL_BUTTON_PAD)
        self.part.setText(self.part_text(part, c))
        if self.part.property("part") != part:
            self.part.setProperty("part", part)
            self.part.style().unpolish(self.part)  # the style sheet's [part=...] selectors read it again
            self.part.style().polish(self.part)

    def set_selected(self, on: bool):
        if hasattr(self.view, "set_highlight"):
            self.view.set_highlight(on)
        if on == self._selected:
            return  # a style sheet set again restyles the cell and its children (~1 ms)
        self._selected = on
        self.setStyleSheet(
            f"#candidateCell{self.index} {{ border: 2px solid {'#ffd24a' if on else '#444'}; border-radius: 3px; }}"
        )


class _ElidedLabel(QLabel):
    """One line that never wraps or widens its parent: the end is elided, the whole text is the tooltip."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._full = ""
        self._short = ""
        self._symbol = ""
        self._shown = False  # setText has been called (a first "" still sets the tooltip)
        self.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Fixed)
        self.setMinimumWidth(40)

    def setText(self, text: str, short: str = "", symbol: str = ""):
        """``short``: shown instead of ``text`` when that does not fit (elided in
        turn); ``symbol``: shown alone when even ``short`` does not fit ("♪", not
        "♪ lou…")."""
        if (text or "", short or "", symbol or "") == (self._full, self._short, self._symbol) and self._shown:
            return  # the same words: eliding them again would give the same line
        self._shown = True
        self._full = text or ""
        self._short = short or ""
        self._symbol = symbol or ""
        self.setToolTip(self._full)
        self._elide()

    def text(self) -> str:
        return self._full

    def shown_text(self) -> str:
        return super().text()

    def _elide(self):
        fm, width = self.fontMetrics(), max(20, self.width())
        text = self._full
        if self._short and fm.horizontalAdvance(text) > width:
            text = self._short
            if self._symbol and fm.horizontalAdvance(text) > width:
                text = self._symbol
        super().setText(fm.elidedText(text, Qt.ElideRight, width))

    def resizeEvent(self, ev):
        super().resizeEvent(ev)
        self._elide()


def _good_so_far(entry, page, marks) -> set[int]:
    """The bar's Good moves: those its search has taken in (marked on earlier pages),
    less the ones unmarked on this page, and this page's marks (a Search moves the
    marks into the search: the count must not fall to 0 then)."""
    taken = set(entry.good) if entry else set()
    return (taken - (set(page) - set(marks))) | set(marks)


def reason_text(reason, labels_of) -> tuple[str, str, str]:
    """The line under a preview saying why it is on the page, its short form for
    a narrow cell, and the symbol alone for a narrower one (the tooltip keeps the
    long one). A move's name is never cut to its symbol: the name is the point."""
    kind, ref = reason
    if kind == "like" and ref is not None:
        name, tag = labels_of(ref)
        move = (name + tag).strip()
        return i18n.tr("like your ★ {move}", move=move), "★ " + move, ""
    if kind == "music":
        return i18n.tr("fits this bar's loudness"), i18n.tr("♪ loudness"), "♪"
    return i18n.tr("something new"), i18n.tr("✦ new"), "✦"


class CandidatePanel(QWidget):
    markRequested = Signal(int, bool)  # segment id, good
    badRequested = Signal(int, bool)  # segment id, "Not like this" on/off
    moreLikeRequested = Signal(int)  # segment id
    partRequested = Signal(int, str)  # segment id, the body part its mark is on (PART_ORDER)
    focusRequested = Signal(str)  # a Focus name (engine.search.session.FOCUSES)
    searchRequested = Signal()
    differentRequested = Signal()  # Something different
    clearFilterRequested = Signal()  # the bar's search over the whole library again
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
        self.filter_line = FilterLine(self)  # the bar's search filter, when it has one, and Clear
        self.filter_line.clearRequested.connect(self.clearFilterRequested)
        outer.addWidget(self.filter_line)
        grid = QGridLayout()
        grid.setSpacing(4)
        self._grid = grid
        self.cells: list[_Cell] = []
        for i in range(ROWS * COLS):
            cell = _Cell(i, view_factory, self)
            cell.clicked.connect(self._cell_clicked)
            cell.good.toggled.connect(lambda on, i=i: self._toggled(self.markRequested, i, on))
            cell.bad.toggled.connect(lambda on, i=i: self._toggled(self.badRequested, i, on))
            cell.more.clicked.connect(lambda _=False, i=i: self._more_clicked(i))
            cell.part.clicked.connect(lambda _=False, i=i: self._part_clicked(i))
            grid.addWidget(cell, i // COLS, i % COLS)
            self.cells.append(cell)
        outer.addLayout(grid, 1)
        buttons = QHBoxLayout()
        self.texts = i18n.Texts(self)
        self.search_button = QPushButton(self)
        self.search_button.setObjectName("searchButton")
        self.texts.add(self.search_button.setText, lambda: i18n.tr("Search"))
        self.texts.add(self.search_button.setToolTip,
                       lambda: i18n.tr("Show six new candidates, chosen from the ones you marked good"))
        self.different_button = QPushButton(self)
        self.different_button.setObjectName("differentButton")
        self.texts.add(self.different_button.setText, lambda: i18n.tr("Something different"))
        self.texts.add(self.different_button.setToolTip,
                       lambda: i18n.tr("Show six candidates unlike every one shown for this bar; your marks stay"))
        self.set_button = QPushButton(self)
        self.set_button.setObjectName("setButton")
        self.texts.add(self.set_button.setText, lambda: i18n.tr("Set"))
        self.texts.add(self.set_button.setToolTip,
                       lambda: i18n.tr("Assign the selected candidate to the selected bar and lock it"))
        for b in (self.search_button, self.different_button, self.set_button):
            b.setFocusPolicy(Qt.TabFocus)
        self.search_button.clicked.connect(self.searchRequested)
        self.different_button.clicked.connect(self.differentRequested)
        self.set_button.clicked.connect(self.setRequested)
        from .dialogs import focus_combo, retitle_focus

        self.focus_label = QLabel(self)
        self.texts.add(self.focus_label.setText, lambda: i18n.tr("Focus"))
        self.focus = focus_combo(self, model.settings.get("focus", DEFAULT_SETTINGS["focus"]))
        self.focus.currentIndexChanged.connect(self._focus_changed)
        self.texts.add(lambda: retitle_focus(self.focus))
        buttons.addWidget(self.search_button)
        buttons.addWidget(self.different_button)
        buttons.addWidget(self.set_button)
        buttons.addWidget(self.focus_label)
        buttons.addWidget(self.focus)
        outer.addLayout(buttons)

        self._updating = False
        self._waiting = ""  # what the window is preparing ("Preparing the demo…"), shown instead of the advice
        # While the song plays, the previews follow its clock, so a bar's
        # candidates move in time with that bar's music when it is heard.
        self.music_clock = None  # callable -> seconds, or None when not playing
        self._bar: Optional[int] = None
        self._loop = 1.0
        self.in_place = False  # set_in_place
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
        model.groupChanged.connect(self.refresh)  # a mode: the bar's move is its leader's
        model.songChanged.connect(self.refresh)
        model.settingsChanged.connect(self.refresh)
        self.texts.add(self.refresh)  # the header and the names again after a language switch
        # a document arriving changes song, library, bars and selection at once: one refresh at its end
        self._stale = False
        model.batchEnded.connect(lambda: self.refresh() if self._stale else None)

    def width_for_words(self) -> int:
        """The panel's width (px) at which every card is wide enough to show its
        "Good" word beside the star (cells of ``COMPACT_CELL_WIDTH`` or more)."""
        m = self.layout().contentsMargins()
        return COLS * COMPACT_CELL_WIDTH + (COLS - 1) * self._grid.spacing() + m.left() + m.right() + COLS

    # ------------------------------------------------------------------ model -> view
    def set_in_place(self, on: bool) -> None:
        """Every preview shows a travelling move on the spot with an arrow (True), or
        frames its whole travel (False); see ``SkeletonView.set_in_place``."""
        self.in_place = bool(on)
        for cell in self.cells:
            if hasattr(cell.view, "set_in_place"):
                cell.view.set_in_place(self.in_place)

    def set_waiting(self, text: str = ""):
        """Say what is being prepared (until ``set_waiting("")``), instead of advice
        that would contradict it ("Open a song to start." while the demo loads)."""
        self._waiting = text or ""
        self.refresh()

    def refresh(self):
        model = self.model
        self._stale = model.in_batch
        if self._stale:
            return
        bar = model.selected_bar
        ready = model.ready and bar is not None
        page: list[int] = []
        marks: list[int] = []
        pending = False
        if ready:
            cached = model.searches.cached_page(bar)
            if cached is None:
                pending = True  # a large library takes a moment: ask for it, show it when it comes
                self.pageNeeded.emit(bar)
            else:
                page, marks = cached, model.searches.marks(bar)
        self._updating = True
        try:
            new_bar = bar if ready else None
            if new_bar != self._bar:
                self.clock.restart()
            self._bar = new_bar
            summary = None  # the bar's search filter (plain values), when it has one
            if ready:
                start, end = model.bar_time(bar)
                self._loop = max(end - start, 1e-3)
                entry = model.session_entry(bar)
                k = entry.k if entry else 0
                sel = model.selection()
                where = i18n.tr("Bar {bar}", bar=bar + 1)
                if sel is not None and sel[0] != sel[1]:
                    where = i18n.tr("Bars {first}–{last}", first=min(sel) + 1, last=max(sel) + 1)
                text = (where + "  ·  " + (i18n.tr("first page") if k == 0 else i18n.tr("search {number}", number=k))
                        + "  ·  " + i18n.tr("{count} marked good", count=len(_good_so_far(entry, page, marks))))
                st = model.danced_bars()[model.current_dancer][bar]  # a mode's: the move it dances
                if st.segment is not None:
                    how = wording.danced_how(model, model.current_dancer, bar) or (
                        i18n.tr("locked") if st.locked else (i18n.tr("generated") if st.origin == "generated" else i18n.tr("set")))
                    text += "  ·  " + i18n.tr("now: {move} ({how})", move=wording.move_label(model.library, st.segment), how=how)
                summary = model.searches.filter_summary(bar)
                if pending:
                    text = where + "  ·  " + i18n.tr("finding candidates…")
                elif not page:  # say why, rather than show six empty cells
                    text = where + "  ·  " + empty_page_text(summary)
                self.title.setText(text)
            elif self._waiting:
                self.title.setText(self._waiting)
            elif model.song is None:
                self.title.setText(i18n.tr("Open a song to start."))
            elif model.library is None or len(model.library) == 0:
                self.title.setText(i18n.tr("Import a BVH folder to get candidate moves."))
            else:
                self.title.setText(i18n.tr("Click a bar on the timeline to see candidates."))
            self.filter_line.show_summary(summary, model.library)
            labels = candidate_labels(model.library, page) if page else []
            bad = model.searches.bad_marks(bar) if ready else []
            reasons = model.searches.reasons(bar) if ready and page else {}

            def label_of(seg_id):
                return candidate_labels(model.library, [seg_id])[0][:2]
            for i, cell in enumerate(self.cells):
                seg = page[i] if i < len(page) else None
                cell.seg_id = seg
                key = (seg, bar, tuple(sorted(model.grid.items())), id(model.library), id(model.song))
                if key != cell.key:
                    cell.key = key
                    motion = world = None
                    if seg is not None:
                        try:
                            # fitted on a worker with the page (Document.derive_page, search):
                            # computed here only for a page that came otherwise (an undo)
                            motion, world = model.previews.fitted_candidate(seg, bar), model.previews.fitted_world(seg, bar)
                        except Exception as err:
                            self.errorOccurred.emit(engine_text.error_text(err))
                    if motion is not None:
                        cell.view.set_loop(0.0, self._loop)  # first: the motion is then framed once
                        cell.view.set_motion(motion, world)
                    else:
                        cell.view.set_motion(None)
                cell.set_name(*(labels[i] if seg is not None else ("", "", "")))
                cell.good.setEnabled(seg is not None)
                cell.set_good(seg is not None and seg in marks)
                for b in (cell.bad, cell.more, cell.part):
                    b.setEnabled(seg is not None)
                cell.set_part(model.searches.part(bar, seg) if seg is not None and ready else "whole")
                cell.bad.setChecked(seg is not None and seg in bad)
                cell.reason.setText(*(reason_text(reasons[seg], label_of) if seg in reasons else ("",)))
                cell.set_selected(seg is not None and seg == model.selected_candidate)
            self.search_button.setEnabled(ready and bool(page))
            self.different_button.setEnabled(ready and bool(page))
            i = self.focus.findData(model.settings.get("focus", DEFAULT_SETTINGS["focus"]))
            if i >= 0 and i != self.focus.currentIndex():
                self.focus.setCurrentIndex(i)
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
        page = m.searches.cached_page(bar)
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

    def _toggled(self, signal, i: int, on: bool):
        """A Good or Not like this toggle flipped by the user (not by ``refresh``)."""
        if self._updating:
            return
        seg = self.cells[i].seg_id
        if seg is not None:
            signal.emit(seg, on)

    def _more_clicked(self, i: int):
        seg = self.cells[i].seg_id
        if seg is not None:
            self.moreLikeRequested.emit(seg)

    def _part_clicked(self, i: int):
        """The next body part in the toggle's cycle, for the candidate's mark."""
        seg = self.cells[i].seg_id
        if seg is not None:
            current = self.cells[i].part_name
            self.partRequested.emit(seg, PART_ORDER[(PART_ORDER.index(current) + 1) % len(PART_ORDER)])

    def _focus_changed(self, _index: int):
        if self._updating:
            return
        name = self.focus.currentData()
        if name and name != self.model.settings.get("focus"):
            self.focusRequested.emit(name)

    def page_ids(self) -> list[Optional[int]]:
        return [c.seg_id for c in self.cells]

