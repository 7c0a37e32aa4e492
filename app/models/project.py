"""ProjectModel: everything a Furitsuke project is, with signals when it changes.

State that undo and the project file cover (``snapshot()`` returns all of it):
the song (path + hash), the library path, the beat-grid overrides, the
settings, the group settings, and the dancers (``app.models.dancers``), each
with its name, colour, one ``BarState`` per bar (segment, locked, origin), the
search of each bar that has one (an immutable ``engine.search.pages.BarSearch``,
kept live in ``searches`` for the current dancer, :mod:`app.models.search`;
only the file and ``snapshot()`` turn it into JSON), and its generated dance.
The dance is derived data: the file keeps the assignments it was built from
and the editor rebuilds it on open.

The bars, searches and dance the methods below read and set are the
*current* dancer's (``current_dancer``, chosen on the timeline; not an edit),
unless a ``dancer`` index is given: a command keeps the dancer it was made
for, so its undo lands there whichever dancer is current by then.

A bar that was never searched has no session entry: its first page is derived
from the library and the bar's music (deterministic), so merely selecting a
bar changes nothing. The first edit of the bar's search (a mark or a Search)
stores the entry, through an undoable command.

Views read this model and push commands (``app/commands``); commands call the
setters below. Engine calls happen here, never in views. Beside the model, not
in it: the candidates' previews (``app.models.previews.Previews``, kept in
``model.previews``), the engine jobs the document starts
(``app.models.engine_jobs``) and the words a move is named by
(``app.wording.move_label``).
"""
from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
from PySide6.QtCore import QObject, Signal

from engine import project as project_file
from engine import project_group
from engine.music.beat_grid import grid_key, tap_tempo
from engine.hashing import array_digest
from engine.search.pages import BarSearch, SearchPages
from engine.dance import DEFAULT_FPS, DEFAULT_MUSIC_WEIGHT
from engine.search.session import DEFAULT_FOCUS, DEFAULT_RHO
from engine.search.similarity import DEFAULT_MEASURE

from .dancers import Dancer, new_dancer
from .previews import Previews
from .search import PAGE_SIZE, BarSearches

# "similarity" and "focus": what new searches use (engine.search.similarity.MEASURES,
# engine.search.session.FOCUSES); a bar's session keeps those it was started with.
# The views read their defaults here too (Settings, the candidate panel's Focus).
DEFAULT_SETTINGS = {"rho": DEFAULT_RHO, "music_weight": DEFAULT_MUSIC_WEIGHT, "fps": DEFAULT_FPS,
                    "similarity": DEFAULT_MEASURE, "focus": DEFAULT_FOCUS}


@dataclass(frozen=True)
class BarState:
    """One bar of the timeline. ``origin`` is "user" (Set), "generated" or None."""

    segment: Optional[int] = None
    locked: bool = False
    origin: Optional[str] = None

    def to_json(self) -> dict:
        return {"segment": self.segment, "locked": self.locked, "origin": self.origin}

    @staticmethod
    def from_json(d: dict) -> "BarState":
        seg = d.get("segment")
        origin = d.get("origin")
        if origin not in (None, "user", "generated"):
            origin = "user"
        return BarState(segment=None if seg is None else int(seg), locked=bool(d.get("locked", False)), origin=origin)


EMPTY = BarState()


def tap_bpm(times) -> Optional[float]:
    """The tempo (BPM) a run of taps (s) gives so far, as the grid will follow it
    (``engine.music.beat_grid.tap_tempo``); None before two taps at different times."""
    try:
        return float(tap_tempo(times)[0]) if len(times) >= 2 else None
    except ValueError:
        return None


def empty_group(n_dancers: int) -> dict:
    """The group settings of ``n_dancers`` dancers nobody has set: the defaults, as a
    project file's ``group`` reads (``engine.project_group.check_group``)."""
    return project_group.check_group({}, n_dancers, 0)


def dance_digest(dance) -> Optional[str]:
    """A hash of a dance's motion and assignments (exact state comparison in tests)."""
    if dance is None:
        return None
    m = dance.motion
    return array_digest(np.asarray(m.root_pos, dtype=np.float64), np.asarray(m.local_rot, dtype=np.float64),
                        np.asarray(dance.assignments, dtype=np.int64), dance.fps)


class ProjectModel(QObject):
    barsChanged = Signal()
    selectionChanged = Signal()
    songChanged = Signal()
    libraryChanged = Signal()
    danceChanged = Signal()
    sessionChanged = Signal(int)
    pageReady = Signal(int)  # a bar's derived first page was computed in the background
    settingsChanged = Signal()
    projectPathChanged = Signal()
    demoChanged = Signal(bool)
    gridRejected = Signal(str)  # a beat grid the song cannot take; views show the grid in force again
    batchEnded = Signal()  # the end of :meth:`batch`: views that waited draw once
    dancersChanged = Signal()  # a dancer added, removed, renamed or moved
    currentDancerChanged = Signal(int)  # another dancer is the one edited (its index)
    groupChanged = Signal()  # the group settings (modes, formations, contacts, hold on spot) were replaced
    stagedChanged = Signal()  # the staged group (``staged``) was replaced

    def __init__(self, parent=None):
        super().__init__(parent)
        self.project_path: Optional[str] = None
        self.song = None  # engine.music.song.Song with the current grid applied
        self._base_song = None  # the song as analysed, before overrides
        self._songs_by_grid: dict = {}
        self.song_path: Optional[str] = None
        self.song_sha256: Optional[str] = None
        self.library = None  # engine.library.store.Library
        self.library_path: Optional[str] = None
        self.grid = {"bpm": None, "first_downbeat": None}
        self.settings = dict(DEFAULT_SETTINGS)
        self.searches = BarSearches(self, DEFAULT_SETTINGS)  # the bars' searches (state) and what is derived from them
        self._dancers: list[Dancer] = []
        self._current = 0
        self._one_dancer()
        self.group = empty_group(1)  # see set_group
        self.staged = None  # derived: the dancers' dances placed on the stage, see set_staged
        self._selection: Optional[tuple[int, int]] = None
        self.selected_candidate: Optional[int] = None
        self.previews = Previews(self, limit=64 + PAGE_SIZE)  # derived: the candidates' fitted motions
        self._is_demo = False
        self._revisions: dict[str, int] = {}  # see revision()
        self._batch_depth = 0

    @contextlib.contextmanager
    def batch(self):
        """Many changes that end in one state (a document arriving): the signals go
        out as always, and views that are costly to redraw may wait while
        ``in_batch`` and draw once on ``batchEnded``."""
        self._batch_depth += 1
        try:
            yield
        finally:
            self._batch_depth -= 1
            if not self._batch_depth:
                self.batchEnded.emit()

    @property
    def in_batch(self) -> bool:
        return self._batch_depth > 0

    # ------------------------------------------------------------------ reading
    def revision(self, *aspects: str) -> tuple:
        """Counters that change whenever what they name changes, for a background
        job to tell whether its result still fits (``JobManager.start(...,
        valid_while=...)``): ``"song"`` (the song or its grid), ``"library"``,
        ``"bars"``, ``"locks"`` (the locked assignments), ``"dance"``,
        ``"settings:<key>"``, ``"group"`` (modes, formations, contacts), ``"session:<bar>"`` (that bar's search; also
        changed when every bar's is replaced)."""
        r = self._revisions
        return tuple((r.get("sessions", 0), r.get(a, 0)) if a.startswith("session:") else r.get(a, 0) for a in aspects)

    def _bump(self, *aspects: str) -> None:
        for a in aspects:
            self._revisions[a] = self._revisions.get(a, 0) + 1

    _NEW_TIMELINE = ("song", "bars", "locks", "sessions", "dance")

    # ------------------------------------------------------------------ the dancers
    def _one_dancer(self) -> None:
        """The dancers of a new project: one, with the default name and colour."""
        pages = self.searches.pages
        pages.replace({})
        self._dancers = [Dancer(project_file.default_dancer_name(0), project_file.DANCER_COLOURS[0], [], pages)]
        self._current = 0

    @property
    def _bars(self) -> list[BarState]:
        return self._dancers[self._current].bars

    @_bars.setter
    def _bars(self, bars) -> None:
        self._dancers[self._current].bars = bars

    @property
    def dance(self):
        """The current dancer's generated dance (``engine.dance.compose.Dance``), or None."""
        return self._dancers[self._current].dance

    @dance.setter
    def dance(self, dance) -> None:
        self._dancers[self._current].dance = dance

    @property
    def n_dancers(self) -> int:
        return len(self._dancers)

    @property
    def current_dancer(self) -> int:
        """The index of the dancer the bars, searches and dance are read from and edited."""
        return self._current

    def dancer(self, i: int) -> Dancer:
        """Dancer ``i`` (read it; change it only through the setters)."""
        return self._dancers[i]

    def dancers(self) -> list[Dancer]:
        return list(self._dancers)

    def dancer_names(self) -> list[str]:
        return [d.name for d in self._dancers]

    def _which(self, dancer: Optional[int]) -> Dancer:
        return self._dancers[self._current if dancer is None else dancer]

    def set_current_dancer(self, i: int) -> None:
        """Edit dancer ``i`` from now on (the timeline row clicked). Not an edit: nothing
        of the document changes, the views show that dancer's bars, searches and dance."""
        i = int(i)
        if i == self._current or not 0 <= i < len(self._dancers):
            return
        self._current = i
        self.searches.pages = self._dancers[i].pages
        self.selected_candidate = None
        self.currentDancerChanged.emit(i)
        self.barsChanged.emit()
        self.danceChanged.emit()
        self.selectionChanged.emit()

    def new_dancer(self) -> Dancer:
        """A dancer that Add would add (not added): the next free name and colour, empty bars."""
        return new_dancer(self._dancers, self.n_bars, EMPTY)

    def _dancers_replaced(self, dancers: list[Dancer], group: dict, current: int) -> None:
        self._bump(*self._NEW_TIMELINE[1:])
        self._dancers = list(dancers)
        self._current = max(0, min(int(current), len(self._dancers) - 1))
        self.searches.pages = self._dancers[self._current].pages
        self._set_group(group)  # its listeners read the dancers: they are all in place now
        self.selected_candidate = None
        self.dancersChanged.emit()
        self.currentDancerChanged.emit(self._current)
        self.barsChanged.emit()
        self.danceChanged.emit()
        self.selectionChanged.emit()

    def group_with_dancer(self, i: int) -> dict:
        """The group settings once a dancer is inserted at ``i`` (``engine.project_group``)."""
        return project_group.group_with_dancer(self.group, i)

    def group_without_dancer(self, i: int) -> dict:
        """The group settings once dancer ``i`` is removed."""
        return project_group.group_without_dancer(self.group, i)

    def group_on_bars(self, n_bars: int) -> dict:
        """The group settings for a song of ``n_bars`` bars (a new beat grid)."""
        return project_group.group_on_bars(self.group, n_bars)

    def group_reordered(self, order) -> dict:
        """The group settings for the dancers in a new ``order`` (``order[k]``: old index)."""
        return project_group.group_reordered(self.group, order)

    def insert_dancer(self, i: int, dancer: Dancer, group: dict) -> None:
        """Put ``dancer`` at index ``i`` (it becomes the current one) with the group settings
        for the new dancers (``engine.project_group.group_with_dancer``)."""
        dancers = list(self._dancers)
        dancers.insert(i, dancer)
        self._dancers_replaced(dancers, group, i)

    def remove_dancer(self, i: int, group: dict) -> None:
        """Take dancer ``i`` out (never the last one), with the group settings without it;
        the current dancer stays current, or the one now at its place when it was ``i``."""
        if len(self._dancers) < 2:
            raise ValueError("a project keeps at least one dancer")
        dancers = list(self._dancers)
        del dancers[i]
        current = self._current - 1 if self._current > i else min(self._current, len(dancers) - 1)
        self._dancers_replaced(dancers, group, current)

    def reorder_dancers(self, order, group: dict) -> None:
        """The dancers in a new order (``order[k]``: the old index of the dancer now at
        ``k``) with the group settings for it; the current dancer stays current."""
        order = [int(k) for k in order]
        if sorted(order) != list(range(len(self._dancers))):
            raise ValueError(f"{order} is not an order of {len(self._dancers)} dancers")
        self._dancers_replaced([self._dancers[k] for k in order], group, order.index(self._current))

    def _set_group(self, group: dict) -> None:
        self._bump("group")
        self.group = group
        self.groupChanged.emit()

    def set_group(self, group: dict) -> None:
        """Replace the group settings (``engine.project_group``'s shape, checked against the
        dancers and bars here, so a command can never leave a group the file would refuse)."""
        self._set_group(project_group.check_group(json.loads(json.dumps(group)), self.n_dancers, self.n_bars))

    def set_staged(self, group) -> None:
        """The group the dancers' dances make on the stage (``engine.group.group.GroupDance``: placed,
        overlaps solved), or None (one dancer, a dancer without a dance, not staged yet).
        Derived data, never in the file nor the undo history: ``app.group_play`` stages it again
        when the group settings or a dance change."""
        if group is not self.staged:
            self.staged = group
            self.stagedChanged.emit()

    @property
    def staged_overlaps(self) -> dict:
        """``(i, j)`` -> the bars the staged pair's bodies overlap in, as the job measured them
        (``GroupDance.overlaps``: ``engine.group.evaluate.overlap_bars``); {} with none."""
        return (self.staged.overlaps if self.staged is not None else None) or {}

    def rename_dancer(self, i: int, name: str) -> None:
        self._dancers[i].name = str(name)
        self.dancersChanged.emit()

    @property
    def is_demo(self) -> bool:
        """Whether this is the built-in demo (not a project of the user's yet)."""
        return self._is_demo

    def set_demo(self, demo: bool) -> None:
        demo = bool(demo)
        if demo != self._is_demo:
            self._is_demo = demo
            self.demoChanged.emit(demo)

    @property
    def analysed_song(self):
        """The song as analysed, before the beat-grid overrides (``song`` has them applied)."""
        return self._base_song

    @property
    def n_bars(self) -> int:
        return len(self._bars)

    def bar(self, i: int, dancer: Optional[int] = None) -> BarState:
        return self._which(dancer).bars[i]

    def bars(self, dancer: Optional[int] = None) -> list[BarState]:
        return list(self._which(dancer).bars)

    def danced(self) -> list[list[tuple]]:
        """What every dancer dances on every bar, the group's modes applied to the bars' moves
        (``engine.project_group.danced_moves``: ``(move, dancer, bar, mode)``, the dancer and bar
        whose own move it is): a follower's bar in unison holds the leader's move, mirrored its
        twin, in canon the one it dances late, in a group move its member's, as the staged
        group dances them; one dancer, or no library: each bar's own move."""
        moves = [[b.segment for b in d.bars] for d in self._dancers]
        if self.library is None or self.n_dancers < 2 or not self.group.get("modes"):
            return [[(m, d, b, "own") for b, m in enumerate(row)] for d, row in enumerate(moves)]
        from engine.group.modes import canon_late_bar, successor

        lib, song, fps = self.library, self.song, float(self.settings["fps"])
        late = None if song is None else (
            lambda first, counts, b: canon_late_bar(song.bar_beats, first, counts, b, fps))  # as staged
        return project_group.danced_moves(self.group, moves, lambda s: lib.segment(int(s)).mirror_of,
                                          lambda s, k: successor(lib, s, k), late)

    def danced_bars(self) -> list[list[BarState]]:
        """Each dancer's bars as the timeline shows them: the move it dances there (``danced``),
        locked and set or generated as the bar it comes from is (a move only a group move gives,
        on a bar of no move of its own: generated)."""
        out = []
        for row in self.danced():
            states = []
            for move, src, bar, _mode in row:
                st = self._dancers[src].bars[bar]
                if move != st.segment:
                    st = BarState(segment=move, locked=st.locked and move is not None,
                                  origin=None if move is None else st.origin or "generated")
                states.append(st)
            out.append(states)
        return out

    def danced_move(self, bar: int, dancer: Optional[int] = None) -> Optional[int]:
        """The move ``dancer`` (default the current one) dances on ``bar`` (``danced_bars``): in a
        group mode its leader's (mirrored, late...), not its own bar's; what "More like this bar's
        move" starts from."""
        return self.danced_bars()[self._current if dancer is None else dancer][bar].segment

    def session_entry(self, bar: int) -> Optional[BarSearch]:
        """The bar's search (an immutable ``BarSearch``), or None when it has none
        or when it is set aside (``BarSearches.live``)."""
        return self.searches.live(bar)

    def sessions(self) -> dict[int, BarSearch]:
        """Every bar's stored search, set aside or not."""
        return self.searches.pages.all()

    def locked_assignments(self, dancer: Optional[int] = None) -> dict[int, int]:
        return {i: b.segment for i, b in enumerate(self._which(dancer).bars) if b.locked and b.segment is not None}

    def selection(self) -> Optional[tuple[int, int]]:
        return self._selection

    @property
    def selected_bar(self) -> Optional[int]:
        return None if self._selection is None else self._selection[0]

    def selected_bars(self) -> list[int]:
        if self._selection is None:
            return []
        a, b = self._selection
        return list(range(min(a, b), max(a, b) + 1))

    def bar_time(self, bar: int) -> tuple[float, float]:
        """(start, end) seconds of a bar."""
        bb = self.song.bar_beats[bar]
        return float(bb[0]), float(bb[4])

    def bar_at_time(self, t: float) -> Optional[int]:
        if self.song is None or self.n_bars == 0:
            return None
        starts = self.song.bar_beats[:, 0]
        i = int(np.searchsorted(starts, t, side="right")) - 1
        if i < 0 or t >= float(self.song.bar_beats[-1, 4]):
            return None
        return i

    def snapshot(self) -> dict:
        """All undoable/persistent state as plain data, for exact comparison."""
        return {
            "song_sha256": self.song_sha256,
            "song_path": self.song_path,
            "library_path": self.library_path,
            "grid": dict(self.grid),
            "settings": dict(self.settings),
            "dancers": [{"name": d.name, "colour": d.colour, "bars": [b.to_json() for b in d.bars],
                         "sessions": json.loads(json.dumps(d.pages.to_json(), sort_keys=True)),
                         "dance": dance_digest(d.dance)} for d in self._dancers],
            "group": json.loads(json.dumps(self.group)),
        }

    # ------------------------------------------------------------------ setters (used by commands)
    def set_bar_states(self, changes: dict[int, BarState], dancer: Optional[int] = None) -> None:
        if not changes:
            return
        bars = self._which(dancer).bars
        locks = self.locked_assignments(dancer)
        for i, st in changes.items():
            bars[i] = st
        self._bump("bars", *(["locks"] if self.locked_assignments(dancer) != locks else []))
        self.barsChanged.emit()

    def set_session(self, bar: int, entry: Optional[BarSearch], dancer: Optional[int] = None) -> None:
        """Set a bar's search (an immutable ``BarSearch``; None: the bar has none)."""
        self._bump(f"session:{bar}")
        self._which(dancer).pages.put(bar, entry)
        self.sessionChanged.emit(bar)

    def set_dance(self, dance, dancer: Optional[int] = None) -> None:
        one = self._which(dancer)
        if dance is one.dance:
            return
        one.dance = dance
        self._bump("dance")
        self.danceChanged.emit()

    def grid_state(self) -> dict:
        """Everything a beat-grid change replaces (see BeatGridCommand): the grid, and every
        dancer's bars, searches and dance (``"dancers"``, in dancer order)."""
        return {"grid": dict(self.grid), "dancers": [{"bars": list(d.bars), "sessions": d.pages.all(),
                                                       "dance": d.dance} for d in self._dancers],
                "group": self.group}

    def set_grid_state(self, state: dict) -> None:
        self._bump(*self._NEW_TIMELINE)
        self.grid = dict(state["grid"])
        self.song = self.song_for_grid(self.grid)
        for d, kept in zip(self._dancers, state["dancers"], strict=True):
            d.bars = list(kept["bars"])
            d.pages.replace(kept["sessions"])
            d.dance = kept["dance"]
        if "group" in state:  # cut to the bars the grid leaves (engine.project_group.group_on_bars)
            self._bump("group")
            self.group = state["group"]  # said once the selection fits the bars too (below)
        self._invalidate_derived()
        # A selection made backwards (shift-click on an earlier bar) has its
        # larger end first: check both ends, or bar 30 of (30, 5) outlives a grid
        # with 16 bars and the candidate panel reads past the song's bars.
        if self._selection is not None and max(self._selection) >= len(self._bars):
            self._selection = None
            self.selected_candidate = None
        self.songChanged.emit()
        self.barsChanged.emit()
        self.danceChanged.emit()
        self.selectionChanged.emit()
        if "group" in state:
            self.groupChanged.emit()

    def set_settings(self, settings: dict) -> None:
        self._bump(*(f"settings:{k}" for k in set(settings) | set(self.settings)
                     if settings.get(k) != self.settings.get(k)))
        self.settings = dict(settings)
        self._invalidate_derived()
        self.settingsChanged.emit()

    def set_selection(self, first: Optional[int], last: Optional[int] = None) -> None:
        """Select a bar (or the range first..last). Not part of the undo history."""
        if first is None or self.n_bars == 0:
            sel = None
        else:
            first = int(np.clip(first, 0, self.n_bars - 1))
            last = first if last is None else int(np.clip(last, 0, self.n_bars - 1))
            sel = (first, last)
        if sel != self._selection:
            self._selection = sel
            self.selected_candidate = None
            self.selectionChanged.emit()

    def set_selected_candidate(self, seg_id: Optional[int]) -> None:
        self.selected_candidate = seg_id
        self.selectionChanged.emit()

    def _invalidate_derived(self) -> None:
        """Forget what is derived from the library, song, grid and settings (the
        bars' first pages, the fitted candidate motions): one place, so a new
        kind of cache cannot be forgotten by one of the setters."""
        self.searches.forget_derived()
        self.previews.clear()

    def reject_grid(self, message: str) -> None:
        """A beat grid the song cannot take was asked for (nothing changed)."""
        self.gridRejected.emit(str(message))

    # ------------------------------------------------------------------ song and library
    def plan_grid_edit(self, edit: dict) -> tuple[Optional[dict], Optional[str]]:
        """``({"edit", "edits"}, None)`` for one beat-grid edit appended to the grid
        (checked by ``engine.music.beat_grid.check_edits``, the song re-gridded on it), or
        ``(None, problem)`` when it does not fit. The dance follows in ``BeatGridCommand``."""
        from engine.music.beat_grid import check_edits
        from engine.errors import FuritsukeError

        try:
            edit = check_edits([edit])[0]
            edits = list(self.grid.get("edits") or []) + [edit]
            self.song_for_grid({"bpm": self.grid.get("bpm"), "first_downbeat": self.grid.get("first_downbeat"),
                                "edits": edits})
        except (ValueError, FuritsukeError) as err:
            return None, str(err)
        return {"edit": edit, "edits": edits}, None

    def dance_on(self, song, assignments=None, dancer: Optional[int] = None):
        """The dance re-rendered on ``song``'s beats (with these ``assignments``, segment
        ids per bar, if given), or None (no dance, or a move is gone).

        ``song`` may have another bar count (a new grid: tap tempo, halve, Beat Grid…):
        the bars that still exist keep their moves, bars the grid added are filled as
        Generate fills unlocked bars (``engine.dance.compose.kept_plan``)."""
        dance = self._which(dancer).dance
        if dance is None or song is None or self.library is None:
            return None
        from engine.dance import compose
        from engine.errors import FuritsukeError

        lib = self.library
        assignments = np.asarray(dance.assignments if assignments is None else assignments)
        try:
            if len(assignments) != len(song.bar_beats):
                plan = compose.kept_plan(lib, song, assignments, dance.locked, music_weight=dance.music_weight)
            else:
                rows = np.array([lib.row(int(s)) for s in assignments], dtype=np.int64)
                plan = compose.Plan(rows=rows, assignments=assignments, locked=np.asarray(dance.locked),
                                    total_cost=dance.total_cost, join_costs=np.asarray(dance.join_costs),
                                    music_weight=dance.music_weight, exact=True)
        except (KeyError, ValueError, IndexError, FuritsukeError):
            return None
        return compose.render(lib, song, plan, fps=dance.fps)

    def grid_origin(self) -> dict:
        """Where the grid in force comes from, for Edit ▸ Beat Grid…: ``{"tempo"}`` (BPM of the
        song as it is now laid out), ``{"detected"}`` (the analysed tempo), ``{"edits"}`` (how
        many beat-by-beat edits), and after a tap tempo ``{"taps", "tap_bpm", "tap_from"}``
        (its tap count, the tempo they gave, the first tap in seconds) and ``{"edits_after"}``
        (edits made since); ``{}`` with no song."""
        if self.song is None:
            return {}
        edits = list(self.grid.get("edits") or [])
        out = {"tempo": float(self.song.tempo), "detected": float(self._base_song.tempo), "edits": len(edits)}
        last = max((i for i, e in enumerate(edits) if e.get("op") == "taps"), default=None)
        if last is not None:
            times = [float(t) for t in edits[last]["times"]]
            out.update(taps=len(times), tap_bpm=tap_bpm(times), tap_from=min(times),
                       edits_after=len(edits) - last - 1)
        return out

    def song_for_grid(self, grid: dict):
        """The analysed song with the grid overrides applied (cached per grid)."""
        if self._base_song is None:
            return None
        key = grid_key(grid)
        if key not in self._songs_by_grid:  # the project's grid, as every command lays the song out on it
            self._songs_by_grid[key] = project_file.song_on_grid(self._base_song, grid)
        return self._songs_by_grid[key]

    def set_song(self, song, grid: Optional[dict] = None, *, keep_bars: bool = False) -> None:
        """Install an analysed song. Empties every dancer's bars and searches unless
        ``keep_bars`` (a project file's, installed by ``apply_loaded``): then each keeps
        its bars, cut or padded to the song's. Every dance goes (it is rebuilt). Not
        undoable: it starts a new timeline."""
        self._bump(*self._NEW_TIMELINE)
        self._base_song = song
        self._songs_by_grid = {}
        self.grid = dict(grid or {"bpm": None, "first_downbeat": None})
        self.song = self.song_for_grid(self.grid)
        self.song_path = str(song.path)
        self.song_sha256 = song.sha256
        n = len(self.song.bars)
        for d in self._dancers:
            d.bars = list(d.bars[:n]) + [EMPTY] * max(0, n - len(d.bars)) if keep_bars else [EMPTY] * n
            if not keep_bars:
                d.pages.replace({})
            d.dance = None
        self._selection = None  # before the group is said: its listeners read the selected bars
        if n:  # keyframes and spans past the new song's last bar go
            self._set_group(project_group.group_on_bars(self.group, n))
        self._invalidate_derived()
        self.songChanged.emit()
        self.barsChanged.emit()
        self.danceChanged.emit()
        self.selectionChanged.emit()

    def set_library(self, library, path=None) -> None:
        # The old library is not closed here: a job may still be reading it; its
        # connection closes when the last reference goes.
        self._bump("library")
        self.library = library
        self.library_path = None if path is None else str(Path(path).resolve())
        self._invalidate_derived()
        self.libraryChanged.emit()

    def apply_take_cut(self, cut: dict, dances: list) -> None:
        """Put a take's cut into the library (Fix tempo…, and its undo: see
        ``Library.restore_cut``) with the dances that go with it (one per dancer)."""
        self.library.restore_cut(cut)
        self._bump("library")
        self._invalidate_derived()
        for k, dance in enumerate(dances):
            self.set_dance(dance, k)
        self.libraryChanged.emit()

    def reset(self) -> None:
        """An empty project (File → New keeps the library)."""
        self._bump(*self._NEW_TIMELINE, *(f"settings:{k}" for k in set(self.settings) | set(DEFAULT_SETTINGS)))
        self.project_path = None
        self._base_song = None
        self._songs_by_grid = {}
        self.song = None
        self.song_path = self.song_sha256 = None
        self.grid = {"bpm": None, "first_downbeat": None}
        self.settings = dict(DEFAULT_SETTINGS)
        self._one_dancer()
        self._set_group(empty_group(1))
        self._selection = None
        self.set_demo(False)
        self._invalidate_derived()
        for sig in (self.songChanged, self.dancersChanged, self.barsChanged, self.danceChanged, self.selectionChanged,
                    self.settingsChanged, self.projectPathChanged):
            sig.emit()

    @property
    def ready(self) -> bool:
        return self.song is not None and self.library is not None and len(self.library) > 0


    # ------------------------------------------------------------------ project file
    def to_json(self, project_path=None) -> dict:
        """The whole project document (what the file and the recovery file hold),
        with paths relative to ``project_path`` (default: where the project is)."""
        project_path = project_path or self.project_path
        song = None
        if self.song_path:
            song = {
                "path": project_file.relative_to_project(self.song_path, project_path),
                "abs_path": str(Path(self.song_path).resolve()),
                "sha256": self.song_sha256,
            }
        library = None
        if self.library_path:
            library = {
                "path": project_file.relative_to_project(self.library_path, project_path),
                "abs_path": self.library_path,
            }
        return {
            "format": project_file.FORMAT,
            "schema_version": project_file.SCHEMA_VERSION,
            "song": song,
            "library": library,
            "grid": dict(self.grid),
            "settings": dict(self.settings),
            "dancers": [{"name": d.name, "colour": d.colour, "bars": [b.to_json() for b in d.bars],
                         "sessions": d.pages.to_json(), "dance": self.dance_document(i)}
                        for i, d in enumerate(self._dancers)],
            "group": json.loads(json.dumps(self.group)),
            "demo": self.is_demo,
        }

    def dance_document(self, dancer: Optional[int] = None) -> dict:
        """The dance as the file keeps it: the assignments it was made of (it is
        rebuilt from them on open), not its motion."""
        d = self._which(dancer).dance
        if d is None:
            return {"generated": False}
        return {"generated": True, "fps": float(d.fps), "assignments": [int(s) for s in d.assignments],
                "total_cost": float(d.total_cost)}

    def apply_loaded(self, d: dict, project_path, song, library, library_path) -> None:
        """Install a parsed (migrated, validated) project document with its song and library
        already opened; the first dancer is the current one. The dances are rebuilt
        afterwards by the caller."""
        self.set_library(library, library_path)
        self._bump("sessions", *(f"settings:{k}" for k in set(self.settings) | set(DEFAULT_SETTINGS)))
        self._selection, self.selected_candidate = None, None  # the bars selected may be gone
        self._one_dancer()
        dancers = []
        for k, one in enumerate(d["dancers"]):
            pages = self.searches.pages if k == 0 else SearchPages()
            pages.load_json(one.get("sessions"))
            bars = [BarState.from_json(b) for b in one.get("bars", [])] if song is not None else []
            dancers.append(Dancer(one["name"], one["colour"], bars, pages))
        self._dancers = dancers
        self._set_group(json.loads(json.dumps(d.get("group") or empty_group(len(dancers)))))
        self.settings = {**DEFAULT_SETTINGS, **(d.get("settings") or {})}
        grid = d.get("grid") or {}
        edits = list(grid.get("edits") or [])
        grid = {"bpm": grid.get("bpm"), "first_downbeat": grid.get("first_downbeat"), **({"edits": edits} if edits else {})}
        if song is not None:
            self.set_song(song, grid, keep_bars=True)
        self.project_path = None if project_path is None else str(project_path)
        self.dancersChanged.emit()
        self.settingsChanged.emit()
        self.projectPathChanged.emit()

    def set_project_path(self, path) -> None:
        self.project_path = None if path is None else str(Path(path).resolve())
        self.projectPathChanged.emit()
