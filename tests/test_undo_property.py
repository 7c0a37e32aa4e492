"""Undo as a property (issue 8, item 6): random sequences of edits through the
real undoable commands, with partial undo/redo steps in between.

Each example builds a project on the built-in demo (song + procedural moves),
sets the undo stack clean (S0), applies a random list of operations the way
the main window does (``do_set``/``do_lock``/``do_clear``/``do_mark``/
``do_search``/``do_generate``/``do_beat_grid``/settings: the same commands and
the same model functions; the engine's Search and Generate run synchronously
here instead of on a worker; and the dancer edits of issue 26: add, remove,
rename and move a dancer, and another dancer made current, which is no edit; and the
group edits, through ``app.group_edits.GroupEdits`` as the stage view and Edit ▸ Group
call it: a dragged formation dot, a preset, a removed keyframe, travel counts, hold on
spot, a mode on a few bars led by one dancer, a contact allowed or taken back; and, on a
library holding a routine (the generated trio), Edit ▸ Set Group Move from Routine on a few
bars, its modes cut by the others' and the others' by it), and checks after every step:

- the undo stack's count/index/clean flag agree with a reference history of
  states (a push discards the redo branch; a discarded clean state is never
  clean again);
- an undo step gives exactly the state before that edit, a redo step exactly
  the state after it; selecting bars changes no state;
- the state is consistent (one bar per bar of the song for every dancer,
  sessions only for existing bars, a locked bar has a segment, the selection
  lies on the bars, 1 to 6 dancers with different names, one formation spot
  per dancer, a group the file reader takes, no dancer in two mode spans on
  one bar).

At the end: undo everything gives S0 exactly, redo everything the final state
exactly (every intermediate state on the way), and replaying the same list
from S0 on a fresh stack gives the same states again (undo left no hidden
state that changes later results). "Exactly" is deep equality of
``ProjectModel.snapshot()`` (plus the song's grid) with every float compared
by its bits.

Also here: the selection through grid changes and their undo (a smaller
property that reaches the bar-count edge quickly), the main window's modified
mark and recovery file against the stack's clean state, and plain regression
tests for what these properties found. The table is docs/robustness/undo.md.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from types import SimpleNamespace

import pytest
from hypothesis import event, given, note, settings
from hypothesis import strategies as st

from test_app_support import demo_paths, demo_song  # noqa: F401  (sets QT_QPA_PLATFORM)

from PySide6.QtGui import QUndoStack  # noqa: E402

from app.commands import (  # noqa: E402
    AddDancerCommand,
    BeatGridCommand,
    ClearBarCommand,
    GenerateCommand,
    LockCommand,
    MoveDancerCommand,
    RemoveDancerCommand,
    RenameDancerCommand,
    SearchCommand,
    SetBarsCommand,
    SetSegmentCommand,
    SettingsCommand,
    mark_good_command,
    search_command,
)
from app.group_edits import GroupEdits  # noqa: E402
from app.group_moves import GroupMoveEdits  # noqa: E402
from app.models.dancers import MAX_DANCERS, usable_name  # noqa: E402
from app.models.engine_jobs import generate_job  # noqa: E402
from app.models.project import ProjectModel  # noqa: E402
from engine import project_group  # noqa: E402
from engine.errors import FuritsukeError  # noqa: E402
from engine.progress import Progress  # noqa: E402


# --------------------------------------------------------------------------- exact state
def exact(x):
    """Plain data with each float replaced by its bits (``float.hex``), so that
    ``==`` tells 0.0 from -0.0 and a NaN equals itself only bit for bit."""
    if isinstance(x, float):
        return ("float", x.hex())
    if isinstance(x, dict):
        return {k: exact(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [exact(v) for v in x]
    return x


def state(m: ProjectModel) -> dict:
    """Everything an undo must restore: the snapshot (bars, locks, origins,
    sessions with page, marks, τ, k, history; grid; settings; dance digest)
    and the song object in use (its grid must follow the grid overrides)."""
    s = m.snapshot()
    song = m.song
    s["song_grid"] = {"settings": dict(song.settings), "n_bars": len(song.bars),
                      "bar_beats": hashlib.sha256(song.bar_beats.tobytes()).hexdigest()}
    return exact(s)


# --------------------------------------------------------------------------- the project
class Demo:
    """The demo library and song (a short repr: hypothesis prints its arguments)."""

    def __init__(self):
        from engine.library.store import Library

        paths = demo_paths()
        self.library_path, self.song = paths.library_path, demo_song()
        self.library = Library.open(self.library_path)

    def __repr__(self):
        return "Demo()"


@pytest.fixture(scope="module")
def demo(qapp):
    """The demo library and song, opened once for the module."""
    d = Demo()
    yield d
    d.library.close()


def fresh_model(demo: Demo) -> ProjectModel:
    m = ProjectModel()
    m.set_library(demo.library, demo.library_path)
    m.set_song(demo.song)
    return m


def edited_start(demo, dance_cache: dict) -> ProjectModel:
    """A project with work in it (a moved downbeat, set and locked bars, a
    searched bar with marks, a generated dance), opened with an empty stack."""
    m = fresh_model(demo)
    stack = QUndoStack()
    first = float(m.song.bar_beats[0, 0])
    stack.push(BeatGridCommand(m, None, first + 0.125))
    ids = [int(i) for i in m.library.ids]
    for b, seg in ((0, ids[3]), (1, ids[40]), (2, ids[41])):
        stack.push(SetSegmentCommand(m, b, seg))
    stack.push(LockCommand(m, [1], False))
    page = m.searches.page(4)
    stack.push(mark_good_command(m, 4, page[2], True))
    stack.push(search_command(m, 4))
    stack.push(mark_good_command(m, 4, m.searches.page(4)[0], True))
    key = ("start", str(demo.library_path))  # the dance of this library's moves
    if key not in dance_cache:
        dance_cache[key] = generate_job(m)[1](Progress())
    stack.push(GenerateCommand(m, dance_cache[key]))
    stack.push(LockCommand(m, [6, 7], True))
    # a formation keyframe: its spots follow the dancers added, removed and moved
    m.group = dict(m.group, formations=[{"bar": 2, "spots": [[0.0, 0.0, 0.0]], "travel_counts": None}])
    stack.clear()  # as if the project had just been opened
    return m


# --------------------------------------------------------------------------- operations
# Bars and picks are drawn large and taken modulo what exists when the step runs
# (the bar count changes with the beat grid), so every step is valid and shrinks to 0.
BAR = st.one_of(st.integers(0, 120), st.integers(-3, -1))  # -1: the last bar
# The far end of the selection: none (a click), a few bars either way, or any bar
# (a shift-click, forwards or backwards).
TO = st.one_of(st.none(), st.integers(-4, 4), st.tuples(st.just("bar"), BAR))
PICK = st.integers(0, 500)
SOURCE = st.sampled_from(["page", "library"])  # a candidate on screen, or any library segment
# Beat-grid overrides: factors of the tracked tempo, or out of range (the view
# shows the error and pushes nothing).
BPM = st.sampled_from([None, 0.5, 0.75, 0.95, 1.0, 2.0, "too slow", "too fast"])
# The first downbeat: moved by part of a beat or a beat, at 0 s, outside the
# song, or at a fraction of its duration (late ones leave only a few bars).
DOWNBEAT = st.one_of(
    st.sampled_from([None, "+eighth", "+beat", "zero", "outside", "negative", 0.2, 0.45, 0.7, 0.85]),
    st.floats(0.0, 0.9, allow_nan=False),
)

OP = st.one_of(
    st.tuples(st.just("set"), BAR, TO, SOURCE, PICK),
    st.tuples(st.just("lock"), BAR, TO, st.booleans()),
    st.tuples(st.just("clear"), BAR, TO),
    st.tuples(st.just("mark"), BAR, SOURCE, PICK, st.booleans()),
    st.tuples(st.just("search"), BAR),
    st.tuples(st.just("generate")),
    st.tuples(st.just("grid"), BPM, DOWNBEAT),
    st.tuples(st.just("settings"), st.sampled_from([0.5, 0.2, 1.0]), st.sampled_from([1.0, 0.0, 0.5]),
              st.sampled_from([30, 60])),
    st.tuples(st.just("select"), BAR, TO),
    st.tuples(st.just("dancer"), st.sampled_from(["add", "add", "remove", "rename", "move", "current"]), PICK),
    st.tuples(st.just("group"), st.sampled_from(["drag", "drag", "preset", "remove", "travel", "hold", "mode",
                                                  "mode", "contact"]), BAR, PICK),
    st.tuples(st.just("undo"), st.integers(1, 4)),
    st.tuples(st.just("redo"), st.integers(1, 4)),
)


@dataclass
class Harness:
    """One model and its undo stack, with the reference history of states:
    ``hist[i]`` is the state with ``i`` commands done; ``clean`` the index the
    stack was last clean at (None once that state was discarded)."""

    m: ProjectModel
    stack: QUndoStack = field(default_factory=QUndoStack)
    hist: list = field(default_factory=list)
    idx: int = 0
    clean: int | None = 0
    trace: list = field(default_factory=list)  # the state after each operation
    pushes: int = 0
    group_moves: int = 0  # group moves set (Set Group Move from Routine)

    def __post_init__(self):
        self.stack.setClean()
        self.hist = [state(self.m)]

    # ---- the main window's edit paths, synchronously
    def _select(self, bar, to=None) -> list[int]:
        """Click ``bar`` (modulo the bar count), shift-click ``to``: the selected bars."""
        n = self.m.n_bars
        first = bar % n
        last = first if to is None else (to[1] % n if isinstance(to, tuple) else first + to)
        self.m.set_selection(first, last)
        return self.m.selected_bars()

    def _candidate(self, bar, source, pick):
        ids = self.m.searches.page(bar) if source == "page" else [int(i) for i in self.m.library.ids]
        return ids[pick % len(ids)] if ids else None

    def _pushed(self):
        self.pushes += 1
        if self.clean is not None and self.clean > self.idx:
            self.clean = None  # the clean state was in the discarded redo branch
        self.hist = self.hist[: self.idx + 1] + [state(self.m)]
        self.idx += 1

    def push(self, cmd):
        self.stack.push(cmd)
        self._pushed()

    def apply(self, op):
        kind, *a = op
        m = self.m
        before = state(m)
        if kind == "set":  # DocumentController.set_candidate: one bar, or one command over a range
            bars = self._select(a[0], a[1])
            seg = self._candidate(m.selected_bar, a[2], a[3])  # picked from the clicked bar's page
            m.set_selected_candidate(seg)
            if len(bars) == 1:
                self.push(SetSegmentCommand(m, bars[0], seg))
            else:
                self.push(SetBarsCommand(m, bars, seg))
        elif kind in ("lock", "clear"):  # do_lock / do_clear push only a change
            bars = self._select(a[0], a[1])
            cmd = LockCommand(m, bars, a[2]) if kind == "lock" else ClearBarCommand(m, bars)
            if cmd.changes_anything:
                self.push(cmd)
            else:
                assert state(m) == before
        elif kind == "mark":  # do_mark, on the clicked bar
            self._select(a[0])
            bar = m.selected_bar
            self.push(mark_good_command(m, bar, self._candidate(bar, a[1], a[2]), a[3]))
        elif kind == "search":  # do_search on the clicked bar: the worker's job, run here
            self._select(a[0])
            bar = m.selected_bar
            before_entry, job = m.searches.search_job(bar)
            after = job(Progress())
            assert m.session_entry(bar) == before_entry
            self.push(SearchCommand(m, bar, before_entry, after))
        elif kind == "generate":  # do_generate: every dancer's free bars
            (_lib, _song, locked), job = generate_job(m)
            dances = job(Progress())
            assert [m.locked_assignments(k) for k in range(m.n_dancers)] == locked
            self.push(GenerateCommand(m, dances))
        elif kind == "dancer":  # Edit ▸ Dancers, the row's menu, a click on a row
            self._dancer(a[0], a[1], before)
        elif kind == "group":  # the stage view, Edit ▸ Group, the bar menu's Group
            pushes = self.pushes
            self._group(a[0], a[1], a[2])
            if self.pushes == pushes:
                assert state(m) == before, "a group edit that pushed nothing changed the project"
        elif kind == "groupmove":  # a move of a routine set on a bar, then Edit ▸ Set Group Move
            self._group_move(*a)
        elif kind == "grid":  # do_beat_grid; an out-of-range value is refused, nothing pushed
            bpm, down = self._grid_values(*a)
            try:
                cmd = BeatGridCommand(m, bpm, down)
            except FuritsukeError:
                assert state(m) == before, "a refused beat grid changed the project"
            else:
                self.push(cmd)
        elif kind == "settings":  # the settings dialog pushes only a change
            new = {"rho": a[0], "music_weight": a[1], "fps": a[2]}
            if new != m.settings:
                self.push(SettingsCommand(m, new))
        elif kind == "select":  # not an edit: no state, no history
            self._select(a[0], a[1])
            assert state(m) == before, "selecting bars changed the project"
        elif kind == "undo":
            for _ in range(a[0]):
                if not self.undo():
                    break
        elif kind == "redo":
            for _ in range(a[0]):
                if not self.redo():
                    break
        self.check()
        check_derived(m)  # once per operation (an undo of 3 steps included)
        self.trace.append(state(m))

    def _dancer(self, what: str, pick: int, before) -> None:
        """DancerEdits: add (at most six), remove (never the last), rename (a usable name
        only), move (to another place), or make another dancer current (no edit)."""
        m = self.m
        n, i = m.n_dancers, pick % m.n_dancers
        if what == "add" and n < MAX_DANCERS:
            self.push(AddDancerCommand(m))
        elif what == "remove" and n > 1:
            self.push(RemoveDancerCommand(m, i))
        elif what == "rename" and usable_name(f"Dancer {pick % 9}", m.dancers(), i) not in (None, m.dancer(i).name):
            self.push(RenameDancerCommand(m, i, f"Dancer {pick % 9}"))
        elif what == "move" and (pick // 7) % n != i:
            self.push(MoveDancerCommand(m, i, (pick // 7) % n))
        elif what == "current":
            m.set_current_dancer(i)
            assert state(m) == before, "making another dancer current changed the project"

    def _group(self, what: str, bar: int, pick: int) -> None:
        """GroupEdits on the clicked bar (the target of a formation edit), as the views call it;
        a mode over a few bars from it, led by one dancer; it pushes only a change."""
        m = self.m
        edits = GroupEdits(SimpleNamespace(model=m, push=self.push, prompter=SimpleNamespace(info=lambda *_: None)))
        n = m.n_dancers
        self._select(bar, pick % 4 if what == "mode" else None)
        if what == "drag":
            edits.move_spot(pick % n, ((pick // 3) % 17 - 8) * 0.25, ((pick // 5) % 9 - 4) * 0.5)
        elif what == "preset":
            edits.preset(("line", "v", "diagonal", "circle", "rows")[pick % 5])
        elif what == "remove":
            edits.remove_keyframe()
        elif what == "travel":
            edits.set_travel_counts((None, 1, 2, 4, 8)[pick % 5])
        elif what == "hold":
            edits.set_hold_on_spot(not m.group["hold_on_spot"])
        elif what == "mode":
            m.set_current_dancer(pick % n)  # the leader (no edit)
            mode, k = (("own", 1), ("unison", 1), ("mirror", 1), ("canon", 1), ("canon", 2), ("canon", 4))[pick % 6]
            edits.set_mode(mode, k)
        elif what == "contact" and n > 1:
            a, b = pick % n, (pick // 7) % n
            if a != b:
                edits.set_contact(a, b, not edits.contact_allowed(a, b))

    def _group_move(self, bar: int, length: int, pick: int) -> None:
        """The creator adds the dancers the routine needs (one command each), sets a move of one of
        its takes on a bar of a dancer (the current one from now), selects a few bars from it and
        sets the group move (``GroupMoveEdits``, as Edit ▸ Set Group Move from Routine does); one
        that cannot be (the take ends before the bars do) pushes nothing and says why."""
        from engine.search.filters import routines

        m = self.m
        takes = next((g for g in routines(m.library) if len(g) > 1), None)
        if takes is None:
            return
        while m.n_dancers < len(takes):
            self.push(AddDancerCommand(m))
        cur = pick % (m.n_dancers - len(takes) + 1)
        take = takes[pick % len(takes)]
        moves = sorted((x for x in m.library.segments if x.take_id == take and not x.mirrored), key=lambda x: x.index)
        first = bar % m.n_bars
        m.set_current_dancer(cur)
        self.push(SetSegmentCommand(m, first, moves[(pick // 3) % max(1, len(moves) - 5)].id, cur))  # 5 bars on
        self._select(first, length)
        said = []
        doc = SimpleNamespace(model=m, push=self.push, prompter=SimpleNamespace(info=said.append))
        before, pushes = state(m), self.pushes
        if not GroupMoveEdits(doc).set_from_routine():
            assert said and self.pushes == pushes and state(m) == before, said
        else:
            self.group_moves += 1

    def undo(self) -> bool:
        """One undo step, checked against the history; False when there is none."""
        if not self.stack.canUndo():
            return False
        self.stack.undo()
        self.idx -= 1
        assert state(self.m) == self.hist[self.idx], f"undo to step {self.idx} did not restore it"
        self.check()
        return True

    def redo(self) -> bool:
        if not self.stack.canRedo():
            return False
        self.stack.redo()
        self.idx += 1
        assert state(self.m) == self.hist[self.idx], f"redo to step {self.idx} did not restore it"
        self.check()
        return True

    def _grid_values(self, bpm, down):
        base = self.m._base_song
        if bpm in ("too slow", "too fast"):
            bpm = 10.0 if bpm == "too slow" else 1000.0
        elif bpm is not None:
            bpm = float(base.tempo) * bpm
        if isinstance(down, float):
            down *= float(base.duration)
        elif down is not None:
            first, beat = float(self.m.song.bar_beats[0, 0]), 60.0 / float(base.tempo)
            down = {"+eighth": first + beat / 2, "+beat": first + beat, "zero": 0.0,
                    "outside": float(base.duration) + 1.0, "negative": -1.0}[down]
        return bpm, down

    def check(self):
        m, s = self.m, self.stack
        assert s.count() == len(self.hist) - 1 and s.index() == self.idx
        assert s.isClean() == (self.idx == self.clean), "the stack's clean flag disagrees with the history"
        assert m.n_bars == len(m.song.bars)
        assert 1 <= m.n_dancers <= MAX_DANCERS and 0 <= m.current_dancer < m.n_dancers
        assert len(set(m.dancer_names())) == m.n_dancers, m.dancer_names()
        assert all(len(f["spots"]) == m.n_dancers for f in m.group["formations"])
        assert project_group.check_group(m.group, m.n_dancers, m.n_bars) == m.group, "a group the file refuses"
        for b in range(m.n_bars):
            for d in range(m.n_dancers):
                spans = [sp for sp in m.group["modes"] if sp["first"] <= b <= sp["last"] and d in sp["dancers"]]
                assert len(spans) <= 1, f"dancer {d + 1} is in two mode spans on bar {b + 1}"
        for k in range(m.n_dancers):
            assert len(m.bars(k)) == m.n_bars, f"dancer {k + 1} has another bar count"
            assert all(0 <= b < m.n_bars for b in m.dancer(k).pages.all()), "a session outlived its bar"
            for b in m.bars(k):
                assert (b.segment is None) == (b.origin is None), b
                assert b.segment is not None or not b.locked, b
        sel = m.selection()
        assert sel is None or (0 <= min(sel) and max(sel) < m.n_bars), f"selection {sel} outside {m.n_bars} bars"
        if m.selected_bar is not None:
            m.searches.page(m.selected_bar)  # what the candidate panel reads


_FRESH_PAGES: dict = {}  # (song, library, grid, rho, bar) -> the first page a fresh model derives


def check_derived(m: ProjectModel) -> None:
    """What the snapshot leaves out, the derived state (the cached first pages the
    candidate panel shows), equals that of a fresh model rebuilt from the
    document: a cache kept across a grid or settings change shows up here.
    (A fresh model's first page depends only on the song, library, grid, ρ and
    bar, so each is derived once per test session.)"""
    bars = {0, m.n_bars // 2, m.n_bars - 1} | ({m.selected_bar} if m.selected_bar is not None else set())
    stored = m.sessions()
    fresh = None
    for b in sorted(bars - set(stored)):
        key = (id(m.analysed_song), id(m.library), tuple(sorted(m.grid.items())), float(m.settings["rho"]), b)
        if key not in _FRESH_PAGES:
            if fresh is None:
                fresh = ProjectModel()
                fresh.apply_loaded(m.to_json(), None, m.analysed_song, m.library, m.library_path)
                assert fresh.grid == m.grid and fresh.n_bars == m.n_bars
            _FRESH_PAGES[key] = fresh.searches.page(b)
        assert m.searches.page(b) == _FRESH_PAGES[key], f"bar {b + 1} shows other candidates than a fresh model of the project"


def run(m: ProjectModel, ops) -> Harness:
    h = Harness(m)
    for op in ops:
        h.apply(op)
    return h


STARTS = st.sampled_from(["empty", "edited"])
OPS = st.lists(OP, min_size=6, max_size=12)
_dances: dict = {}


# 25 sequences in CI (the ci profile's 60 scaled down: each takes about half a
# second); FURITSUKE_FUZZ=long runs 833.
@settings(max_examples=max(1, settings.default.max_examples * 5 // 12))
@given(start=STARTS, ops=OPS)
def test_undo_all_restores_the_start_and_redo_all_the_end(demo, start, ops):
    undo_all_redo_all_replay(demo, start, ops)


def undo_all_redo_all_replay(demo, start, ops) -> None:
    """The property: ``ops`` from ``start``, then undo all, redo all (twice) and a replay (see the module doc)."""
    m = fresh_model(demo) if start == "empty" else edited_start(demo, _dances)
    h = run(m, ops)
    note(f"{h.pushes} commands pushed, stack index {h.idx} of {h.stack.count()}")
    for op in ops:
        event(f"op {op[0]}")
    event(f"pushes {h.pushes}")
    event(f"group moves set {min(h.group_moves, 2)}")
    s0, s1 = h.hist[0], h.hist[-1]
    for _round in range(2):  # from wherever the sequence left the stack, and again from the end
        while h.undo():
            pass
        assert state(m) == s0, "undoing everything did not give the initial state"
        assert h.stack.isClean() == (h.clean == 0)
        while h.redo():
            pass
        assert state(m) == s1, "redoing everything did not give the final state"
    # undo all, drop the stack, replay the same operations: the same states again
    while h.undo():
        pass
    h.stack.clear()
    m.set_selection(None)  # as the first run began
    again = run(m, ops)
    assert again.trace == h.trace, "replaying the edits after undoing them gave other results"


def undo_all_redo_all(h: Harness) -> None:
    """Undo every step (the first state exactly), then redo every one (the last state exactly)."""
    s0, s1 = h.hist[0], h.hist[-1]
    while h.undo():
        pass
    assert state(h.m) == s0
    while h.redo():
        pass
    assert state(h.m) == s1


@pytest.fixture(scope="module")
def routine_demo(qapp, tmp_path_factory):
    """The demo library (a copy) with the generated trio imported as one routine, and the demo song."""
    import shutil

    from engine.demo.routine import TRIO_SPOTS, add_routine
    from engine.library.store import Library

    folder = tmp_path_factory.mktemp("routine-demo")
    d = Demo.__new__(Demo)
    d.song, d.library_path = demo_song(), folder / "demo.sqlite"
    shutil.copyfile(demo_paths().library_path, d.library_path)
    d.library = Library.open(d.library_path)
    add_routine(d.library, folder / "generated_routine", spots=TRIO_SPOTS)
    yield d
    d.library.close()


# The group move among every other edit, drawn about one step in five.
GROUP_MOVE = st.tuples(st.just("groupmove"), BAR, st.integers(0, 4), PICK)
MOVE_OPS = st.lists(st.integers(0, 4).flatmap(lambda k: GROUP_MOVE if k == 0 else OP), min_size=6, max_size=12)


@settings(max_examples=max(1, settings.default.max_examples * 5 // 24))
@given(start=STARTS, ops=MOVE_OPS)
def test_group_moves_among_the_edits_undo_exactly(routine_demo, start, ops):
    """The property above on a library holding a routine, with Set Group Move among the edits."""
    undo_all_redo_all_replay(routine_demo, start, ops)


def test_a_group_move_among_modes_dancers_and_generate_is_exact_undo_steps(routine_demo):
    """A fixed run (so each is surely reached): a unison, a group move over part of it (three dancers
    added for it), a mirror over its middle, Generate, a dancer moved and one removed; undo all, redo all."""
    ops = [("dancer", "add", 0), ("group", "mode", 1, 7), ("groupmove", 3, 4, 3), ("group", "mode", 5, 8),
           ("generate",), ("dancer", "move", 8), ("dancer", "remove", 1), ("undo", 2), ("redo", 1)]
    h = run(fresh_model(routine_demo), ops)
    m = h.m
    moves = [x for x in h.hist[5]["group"]["modes"] if x["mode"] == "routine"]
    assert [(x["first"], x["last"]) for x in moves] == [(3, 7)], h.hist[5]["group"]
    parts = [x for x in m.group["modes"] if x["mode"] == "routine"]
    assert [(x["first"], x["last"]) for x in parts] == [(3, 4), (6, 7)], m.group
    undo_all_redo_all(h)


SELECTION_OPS = st.lists(st.one_of(
    st.tuples(st.just("select"), BAR, st.tuples(st.just("bar"), BAR)),  # a range, either way
    st.tuples(st.just("grid"), BPM, DOWNBEAT),
    st.tuples(st.just("undo"), st.integers(1, 2)),
    st.tuples(st.just("redo"), st.integers(1, 2)),
), min_size=2, max_size=10)


@given(ops=SELECTION_OPS)
def test_the_selection_stays_on_the_bars_through_grid_changes_and_their_undo(demo, ops):
    """The selection is not undo state, but a grid change (done, undone or
    redone) that leaves fewer bars must not leave it past the last bar."""
    h = run(fresh_model(demo), ops)
    while h.undo():
        pass
    while h.redo():
        pass


# --------------------------------------------------------------------------- regressions
def test_a_backward_selection_past_the_new_last_bar_is_dropped_by_a_grid_change(demo):
    """Found by the property above: a selection made backwards, (30, 5), kept
    bar 30 selected when half the tempo left 16 bars (only its second end was
    checked), and the candidate panel then read bar 30 of the song."""
    m = fresh_model(demo)
    n0 = m.n_bars
    m.set_selection(n0 - 2, 3)
    m.set_selected_candidate(m.searches.page(n0 - 2)[0])
    stack = QUndoStack()
    stack.push(BeatGridCommand(m, float(m.song.tempo) / 2.0, None))
    assert m.n_bars < n0 - 2
    assert m.selection() is None and m.selected_bar is None and m.selected_candidate is None
    stack.undo()
    m.set_selection(n0 - 2, 3)
    stack.redo()
    assert m.selection() is None
    # a selection that still fits is kept, whichever way it was made
    stack.undo()
    m.set_selection(5, 2)
    stack.redo()
    assert m.selection() == (5, 2)


def test_a_first_page_found_for_a_replaced_song_is_dropped_even_at_the_same_address(demo, monkeypatch):
    """The derived first page of a bar comes back from a worker with a key saying
    what it was computed from. The key held id()s of the song and library; a
    song freed while the job ran can leave its address to the next one, and the
    old song's page was then taken for the new song's bar. Every object
    reusing one address is simulated by making id() constant."""
    import app.models.project as project_module

    monkeypatch.setattr(project_module, "id", lambda obj: 0, raising=False)
    m = fresh_model(demo)
    key, job = m.searches.first_entry_job(3)
    entry = job()
    other = demo.song.with_grid(first_downbeat=float(demo.song.bar_beats[2, 0]))  # another song: other bars
    m.set_song(other)
    m.searches.put_first_entry(3, key, entry)
    assert m.searches.cached_page(3) is None, "a page computed for the old song was kept"
    # a result for the song and library in use is kept
    key, job = m.searches.first_entry_job(3)
    m.searches.put_first_entry(3, key, job())
    assert m.searches.cached_page(3) == m.searches.first_entry(3).page


# --------------------------------------------------------------------------- the window's modified flag
@pytest.fixture(scope="module")
def window(qapp, demo, tmp_path_factory):
    """One main window on the demo for the module (its own user data folder:
    the recovery file is checked)."""
    from app.views.main_window import MainWindow
    from test_app_support import make_home

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FURITSUKE_HOME", str(make_home(tmp_path_factory.mktemp("undo-window"))))
        win = MainWindow(interactive=False)
        win.model.set_library(demo.library, demo.library_path)
        win.model.set_song(demo.song)
        yield win
        win.wait_idle(60)
        win.undo_stack.setClean()
        win.model.set_library(None)  # the demo fixture closes the library after this
        win.close()


WINDOW_OPS = st.lists(st.one_of(
    st.tuples(st.just("set"), BAR, TO, SOURCE, PICK),
    st.tuples(st.just("lock"), BAR, TO, st.booleans()),
    st.tuples(st.just("clear"), BAR, TO),
    st.tuples(st.just("mark"), BAR, SOURCE, PICK, st.booleans()),
    st.tuples(st.just("grid"), BPM, DOWNBEAT),
    st.tuples(st.just("undo"), st.integers(1, 3)),
    st.tuples(st.just("redo"), st.integers(1, 3)),
    st.tuples(st.just("save")),
), min_size=2, max_size=12)


@settings(max_examples=max(1, settings.default.max_examples // 4))
@given(ops=WINDOW_OPS)
def test_the_window_is_modified_exactly_when_the_stack_is_off_its_clean_state(window, tmp_path_factory, ops):
    """The title's [*] and the recovery file follow the undo stack: saved (or
    opened) = clean = not modified and no recovery file; an edit = modified,
    recovery file written; undoing back to the saved state = not modified again
    and the recovery file gone; a save in the redo branch that a new edit
    discards can never be reached again."""
    from app import settings as app_settings

    win = window
    win.undo_stack.clear()  # this example starts as if the project had just been opened
    win._restored_dirty = False
    win.model.project_path = None
    h = Harness(win.model, win.undo_stack)
    save_to = tmp_path_factory.mktemp("saved") / "p.furitsuke"
    for op in ops:
        if op[0] == "save":
            assert win.save_project(save_to), win.errors
            h.clean = h.idx
        else:
            h.apply(op)
        win.wait_idle(60)  # the candidate panel's first pages, found on workers
        modified = h.idx != h.clean
        h.check()
        assert win.isWindowModified() == modified == win.is_modified(), f"after {op[0]}"
        assert app_settings.recovery_path().exists() == modified, f"recovery file after {op[0]}"


def test_group_edits_among_dancer_edits_are_exact_undo_steps(demo):
    """A fixed run of the group edits the property draws (so each is surely reached): a dragged
    dot, a preset, a mode, a contact, travel counts and hold on spot, with dancers added,
    removed and moved between them (the group's indices follow); undo all, redo all, exactly."""
    ops = [("dancer", "add", 0), ("dancer", "add", 0), ("group", "drag", 3, 5), ("group", "preset", 3, 3),
           ("group", "mode", 2, 7), ("group", "contact", 0, 1), ("group", "mode", 3, 2), ("dancer", "move", 8),
           ("group", "travel", 3, 3), ("group", "hold", 0, 0), ("dancer", "remove", 1), ("undo", 3), ("redo", 2),
           ("group", "remove", 3, 0), ("group", "drag", 9, 11)]
    h = run(fresh_model(demo), ops)
    m = h.m
    assert h.pushes == 13, h.pushes  # the removal of a dancer undone, and its redo branch dropped
    assert [f["bar"] for f in m.group["formations"]] == [9] and m.n_dancers == 3
    undo_all_redo_all(h)
