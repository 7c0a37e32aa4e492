"""The editor's undo commands (see the package docstring).

The ``*_command(model, ...)`` helpers read the model's current state and
build the command with its before/after values; views call those and push the
result on the one QUndoStack.
"""
from __future__ import annotations

from typing import Callable, Optional

from PySide6.QtGui import QUndoCommand

from ..models.project import EMPTY, BarState, ProjectModel
from ..models.search import BarSearch
from .. import i18n
from .said import said


def _bars_label(bars) -> str:
    bars = sorted(bars)
    if len(bars) == 1:
        return i18n.tr("bar {bar}", bar=bars[0] + 1)
    return i18n.tr("bars {first}–{last}", first=bars[0] + 1, last=bars[-1] + 1)


class _BarStatesCommand(QUndoCommand):
    """Replace some bars' states of the dancer current when it was made; undo puts the old ones back."""

    def __init__(self, model: ProjectModel, old: dict[int, BarState], new: dict[int, BarState],
                 say: Callable[[], str], parent=None):
        super().__init__(parent)
        said(self, say)
        self.model, self.old, self.new = model, dict(old), dict(new)
        self.dancer = model.current_dancer

    def redo(self):
        self.model.set_bar_states(self.new, self.dancer)

    def undo(self):
        self.model.set_bar_states(self.old, self.dancer)


class SetSegmentCommand(_BarStatesCommand):
    """Assign a segment to a bar and lock it (the Set button)."""

    def __init__(self, model: ProjectModel, bar: int, seg_id: int, label: Optional[str] = None):
        old = {bar: model.bar(bar)}
        new = {bar: BarState(segment=int(seg_id), locked=True, origin="user")}
        super().__init__(model, old, new, lambda: i18n.tr("Set bar {bar} to segment {segment}", bar=bar + 1,
                                                          segment=label or str(seg_id)))


class SetBarsCommand(_BarStatesCommand):
    """The Set button on several selected bars: each gets the move and is locked, in one
    step (one command rather than a Qt macro, whose words could not be said again)."""

    def __init__(self, model: ProjectModel, bars, seg_id: int, label: Optional[str] = None):
        bars = sorted(bars)
        old = {b: model.bar(b) for b in bars}
        new = {b: BarState(segment=int(seg_id), locked=True, origin="user") for b in bars}
        super().__init__(model, old, new, lambda: i18n.tr("Set bars {first}–{last} to {move}", first=bars[0] + 1,
                                                          last=bars[-1] + 1, move=label or str(seg_id)))


class LockCommand(_BarStatesCommand):
    """Lock or unlock a range of bars. Empty bars cannot be locked and are skipped."""

    def __init__(self, model: ProjectModel, bars, locked: bool):
        bars = sorted(bars)
        old, new = {}, {}
        for b in bars:
            st = model.bar(b)
            if locked and st.segment is None:
                continue
            if st.locked != locked:
                old[b] = st
                new[b] = BarState(segment=st.segment, locked=locked, origin=st.origin)
        def say():
            label = _bars_label(bars) if bars else ""
            return i18n.tr("Lock {bars}", bars=label) if locked else i18n.tr("Unlock {bars}", bars=label)

        super().__init__(model, old, new, say)

    @property
    def changes_anything(self) -> bool:
        return bool(self.new)


class ClearBarCommand(_BarStatesCommand):
    """Remove the assignment (and lock) of a range of bars."""

    def __init__(self, model: ProjectModel, bars):
        bars = sorted(bars)
        old = {b: model.bar(b) for b in bars if model.bar(b) != EMPTY}
        new = {b: EMPTY for b in old}
        super().__init__(model, old, new, lambda: i18n.tr("Clear {bars}", bars=_bars_label(bars) if bars else ""))

    @property
    def changes_anything(self) -> bool:
        return bool(self.new)


class _SessionCommand(QUndoCommand):
    """A bar's search replaced: ``before`` and ``after`` are immutable
    ``BarSearch`` values (session, page and marks), so undo and redo put back
    exactly what was there, running vectors and all, with no JSON and no search."""

    def __init__(self, model: ProjectModel, bar: int, before: Optional[BarSearch], after: BarSearch,
                 say: Callable[[], str], dancer: Optional[int] = None):
        super().__init__()
        said(self, say)
        self.model, self.bar, self.before, self.after = model, bar, before, after
        # a Search computed on a worker lands on the dancer it was asked for
        self.dancer = model.current_dancer if dancer is None else int(dancer)

    def redo(self):
        self.model.set_session(self.bar, self.after, self.dancer)

    def undo(self):
        self.model.set_session(self.bar, self.before, self.dancer)


class SearchCommand(_SessionCommand):
    """A Search press: the bar's session and page before and after. Redo re-applies
    the stored page; it never searches again."""

    def __init__(self, model: ProjectModel, bar: int, before: Optional[BarSearch], after: BarSearch,
                 more_like: Optional[int] = None, different: bool = False, dancer: Optional[int] = None,
                 from_map: bool = False):
        n = after.k

        def say():
            if from_map:
                return i18n.tr("Moves from the map in bar {bar}", bar=bar + 1)
            if different:
                return i18n.tr("Something different in bar {bar}", bar=bar + 1)
            if more_like is not None:
                return i18n.tr("More like segment {segment} in bar {bar}", segment=more_like, bar=bar + 1)
            text = i18n.tr("Search bar {bar}", bar=bar + 1)
            return text + " " + i18n.tr("(search {number})", number=n) if n else text

        super().__init__(model, bar, before, after, say, dancer)


class MarkGoodCommand(_SessionCommand):
    """A Good or a Not like this mark given or taken away (``kind`` "good" or "bad")."""

    def __init__(self, model: ProjectModel, bar: int, seg_id: int, good: bool, before: Optional[BarSearch], after: BarSearch,
                 kind: str = "good"):
        def say():
            if kind == "bad" and good:
                return i18n.tr("Mark segment {segment} not like this in bar {bar}", segment=seg_id, bar=bar + 1)
            if kind == "bad":
                return i18n.tr("Take back not like this on segment {segment} in bar {bar}", segment=seg_id,
                               bar=bar + 1)
            if good:
                return i18n.tr("Mark segment {segment} good in bar {bar}", segment=seg_id, bar=bar + 1)
            return i18n.tr("Unmark segment {segment} in bar {bar}", segment=seg_id, bar=bar + 1)

        super().__init__(model, bar, before, after, say)
        self.seg_id, self.good = seg_id, good


class MarkPartCommand(_SessionCommand):
    """A candidate's mark put on the whole body, the arms and upper body, or the legs and hips."""

    def __init__(self, model: ProjectModel, bar: int, seg_id: int, part: str, before: Optional[BarSearch],
                 after: BarSearch):
        def say():
            where = {"upper": i18n.tr("the arms and upper body"), "lower": i18n.tr("the legs and hips")}
            return i18n.tr("Judge segment {segment} in bar {bar} on {part}", segment=seg_id, bar=bar + 1,
                           part=where.get(part, i18n.tr("the whole body")))

        super().__init__(model, bar, before, after, say)
        self.seg_id, self.part = seg_id, part


class GenerateCommand(QUndoCommand):
    """Generate: the unlocked bars' old and new assignments and the old and new dance of
    every dancer (``dances``: one per dancer, in order, or a group's ``GroupDance``, whose
    dancers' dances they are), or of the current dancer (one ``Dance``)."""

    def __init__(self, model: ProjectModel, dances):
        super().__init__()
        said(self, lambda: i18n.tr("Generate dance"))
        self.model = model
        if hasattr(dances, "dancers"):  # engine.group.group.GroupDance
            dances = [x.dance for x in dances.dancers]
        if isinstance(dances, (list, tuple)):
            if len(dances) != model.n_dancers:
                raise ValueError(f"{len(dances)} dances for {model.n_dancers} dancers")
            pairs = list(enumerate(dances))
        else:
            pairs = [(model.current_dancer, dances)]
        self.steps = []  # (dancer, old bars, new bars, old dance, new dance)
        for k, dance in pairs:
            old, new = {}, {}
            for b, seg in enumerate(dance.assignments):
                st = model.bar(b, k)
                if st.locked:
                    continue
                state = BarState(segment=int(seg), locked=False, origin="generated")
                if state != st:
                    old[b], new[b] = st, state
            self.steps.append((k, old, new, model.dancer(k).dance, dance))

    def redo(self):
        for k, _old, new, _old_dance, dance in self.steps:
            self.model.set_bar_states(new, k)
            self.model.set_dance(dance, k)

    def undo(self):
        for k, old, _new, dance, _new_dance in reversed(self.steps):
            self.model.set_bar_states(old, k)
            self.model.set_dance(dance, k)


class BeatGridCommand(QUndoCommand):
    """Tempo / first-downbeat correction, or beat-by-beat edits (``edits``). The bar
    count may change, so the whole grid state (grid, bars, sessions, dance) is kept
    before and after.

    The dance follows the new grid (``ProjectModel.dance_on``): re-fitted on the bars
    that still exist, bars the grid added filled as Generate would (they are
    "generated" bars, as the dance says), so the timeline, the header and Export
    agree about what is generated."""

    def __init__(self, model: ProjectModel, bpm: Optional[float], first_downbeat: Optional[float],
                 edits: Optional[list] = None, say: Optional[Callable[[], str]] = None):
        super().__init__()
        self.model = model
        self.before = model.grid_state()
        # ``edits``: the beat-by-beat edits (engine.music.beat_grid); None keeps the current ones.
        edits = list(model.grid.get("edits") or []) if edits is None else list(edits)
        grid = {"bpm": bpm, "first_downbeat": first_downbeat}
        if edits:
            grid["edits"] = edits
        new_song = model.song_for_grid(grid)
        self.after = {"grid": grid, "dancers": [_dancer_on_grid(model, k, new_song) for k in range(model.n_dancers)],
                      "group": model.group_on_bars(len(new_song.bars))}
        said(self, say or (lambda: _grid_change(bpm, first_downbeat)))

    def redo(self):
        self.model.set_grid_state(self.after)

    def undo(self):
        self.model.set_grid_state(self.before)


def _dancer_on_grid(model: ProjectModel, k: int, new_song) -> dict:
    """Dancer ``k``'s bars, searches and dance on a new grid (``new_song``'s bars)."""
    n, before = len(new_song.bars), model.n_bars
    bars = model.bars(k)[:n] + [EMPTY] * max(0, n - before)
    # The bars now cover other stretches of music: their sessions' music
    # term is stale. Sessions keep their marks and pages (the user's work).
    sessions = {b: e for b, e in model.dancer(k).pages.all().items() if b < n}
    dance = model.dance_on(new_song, dancer=k)
    if dance is not None:
        for b in range(min(before, n), n):
            bars[b] = BarState(segment=int(dance.assignments[b]), locked=False, origin="generated")
    elif model.dancer(k).dance is not None:
        # The dance could not follow (no way to fill the new bars): the moves only it had
        # given go with it, so no bar says "generated" beside "Press Generate".
        bars = [EMPTY if (b.origin == "generated" and not b.locked) else b for b in bars]
    return {"bars": bars, "sessions": sessions, "dance": dance}


def _grid_change(bpm: Optional[float], first_downbeat: Optional[float]) -> str:
    """Edit ▸ Beat Grid…'s change, in words."""
    parts = []
    if bpm is not None:
        parts.append(i18n.tr("{bpm} BPM", bpm=f"{bpm:g}"))
    if first_downbeat is not None:
        parts.append(i18n.tr("first downbeat {seconds} s", seconds=f"{first_downbeat:.3f}"))
    return i18n.tr("Change beat grid ({change})", change=", ".join(parts)) if parts else i18n.tr("Change beat grid")


# ---------------------------------------------------------------- builders
def mark_good_command(model: ProjectModel, bar: int, seg_id: int, good: bool, kind: str = "good") -> MarkGoodCommand:
    before, after = model.searches.entry_with_mark(bar, seg_id, good, kind)
    return MarkGoodCommand(model, bar, seg_id, good, before, after, kind)


def mark_part_command(model: ProjectModel, bar: int, seg_id: int, part: str) -> MarkPartCommand:
    before, after = model.searches.entry_with_part(bar, seg_id, part)
    return MarkPartCommand(model, bar, seg_id, part, before, after)


def search_command(model: ProjectModel, bar: int, more_like: Optional[int] = None,
                   different: bool = False) -> SearchCommand:
    before, after = model.searches.compute_search(bar, more_like=more_like, different=different)
    return SearchCommand(model, bar, before, after, more_like=more_like, different=different)


class SettingsCommand(QUndoCommand):
    """Change the project's search/generation settings."""

    def __init__(self, model: ProjectModel, settings: dict):
        super().__init__()
        said(self, lambda: i18n.tr("Change settings"))
        self.model, self.old, self.new = model, dict(model.settings), dict(settings)

    def redo(self):
        self.model.set_settings(self.new)

    def undo(self):
        self.model.set_settings(self.old)


class FilterCommand(_SessionCommand):
    """The bar's search filter set or cleared (issue 25): a press whose page is the
    first drawn under the new filter; undo puts back the search as it was."""

    def __init__(self, model: ProjectModel, bar: int, before: Optional[BarSearch], after: BarSearch,
                 dancer: Optional[int] = None):
        cleared = not after.filter.restricts

        def say():
            if cleared:
                return i18n.tr("Clear the filter of bar {bar}", bar=bar + 1)
            return i18n.tr("Filter the search of bar {bar}", bar=bar + 1)

        super().__init__(model, bar, before, after, say, dancer)


def filter_command(model: ProjectModel, bar: int, search_filter) -> FilterCommand:
    before, after = model.searches.compute_search(bar, filter=search_filter)
    return FilterCommand(model, bar, before, after)
