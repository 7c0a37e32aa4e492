"""Relevance-feedback search for one bar (SPEC §4; the paper's eqs. 1, 3, 4).

For the bar ``q``, with ``S_n`` the segments already shown in this session and
``L`` those the creator marked good, the next candidate is

    m = argmax_{m ∈ U \\ S_n}  ρ·rel(q, m) + (1 − ρ)·Φ(m)
    Φ(m) = τ·min_{s ∈ S_n} D(m, s) + (1 − τ)·max_{l ∈ L} Sim(m, l)
    rel(q, m) = 1 − |I_music(q) − I_motion(m)|   (both intensities normalised)

picked greedily, six to a page, each pick joining ``S_n`` before the next. The
min term is 1 while ``S_n`` is empty and the max term 0 while ``L`` is empty.

Choices this module makes where SPEC leaves room (all deliberate):

- **When k and τ change.** ``k`` counts Search presses. ``first_page()`` is
  computed with ``k = 0, τ_0 = 1``; each ``search()`` first sets
  ``k += 1, τ ← 19/20·τ`` and then computes its page, so the page after the
  first press uses ``τ_1 = 0.95``.
- **Good marks accumulate.** ``search(good=ids)`` adds ``ids`` to ``L`` (ids
  already in ``L``, or on any earlier page, are fine); ``unmark=ids`` removes.
  Any library segment may be marked, shown or not.
- **Mirrors.** A mirrored segment and its original are distinct candidates,
  but once one is picked for a page, its twin is barred from that page; on
  guided pages (every focus but ``"paper"``) from every later page too, as if
  it had been shown: a creator who saw a move does not need a slot spent on
  its mirror image (a Good mark on either still finds the other's neighbours).
  ``"paper"`` keeps eq. 1's shown set as it is.
- **Exhaustion.** When fewer than ``page_size`` unshown segments remain the
  page holds what is left; once none remain, pages are empty (``k`` and ``τ``
  still advance with every press).
- **Ties** go to the lower library row (what ``np.argmax`` does).
- **Beyond the paper** (schema 2): ``measure`` chooses ``Sim``
  (``engine.search.similarity.MEASURES``; the paper's is ``"eros"``); ``focus``
  (``FOCUSES``) how pages narrow. ``"paper"`` is eq. 1 with the paper's τ
  schedule; there ``bad`` marks ("Not like this", ``N``) enter Φ as
  ``(1 − τ)·(max_{l∈L} Sim(m, l) − max_{b∈N} Sim(m, b))``, so they push pages
  away from those moves. With ``measure="eros"``, ``focus="paper"`` and no bad
  marks every page is the paper's eq. 1 exactly. The other focuses (the
  default among them) give *guided* pages (:mod:`engine.search.guided`): each press
  is read as "the marked move is nearer to what I want than the rest of the
  page", and the page covers the moves that stay plausible. They keep the
  same state, marks and JSON; ``min_D`` is still kept for the reasons of
  eq. 1, and a guided session also keeps its evidence vector ``V``.
- ``exclude`` ids are never offered (the figure-4 simulation hides its target
  this way); they are not part of ``S_n``.
- ``filter`` (a :class:`engine.search.filters.SearchFilter`, ``set_filter``):
  pages come only from the segments it lets through; marks, ``S_n`` and the
  evidence are unchanged by it (see that module).

Efficiency: the session keeps, per library row, the running
``min_D (N,)`` against ``S_n`` and ``max_sim_L (N,)`` against ``L``. At the
next press the previous page's picks are folded into ``min_D`` and that
press's new good marks into ``max_sim_L``, together: the page's columns
(``similarity_rows``), and a column for each mark that is not on the page
(the kernel reads the library once per six columns either way). Within
a page the greedy step is a *lazy* greedy: the score with last page's
``min_D`` is an upper bound (adding picks can only lower a minimum), so only
the rows whose bound reaches the best exact score found are re-scored against
this page's picks.
The result is exactly the argmax of eq. 1 over all candidates; a page costs a
few passes over O(N·K·D) memory and no N×N matrix ever exists.

Most of a press on a large library is ``Sim`` of every row against the page's
own moves, which depends on nothing but the page. ``prepare_search()``
computes those columns while the page is on screen (the editor does, on a
worker), and the press then computes only the columns of marks that are not
on the page. The page's columns are always computed by the same call, by
themselves, so a prepared press and a cold one give the same bits.

State is plain JSON (``to_json``/``from_json``); the history of pages and
marks is kept so a restored session rebuilds bit-identical running vectors
(by replaying the same folds) and therefore gives the same next page. A
restore is a pass over the library per press of the history, so a program that
keeps searching keeps the live session instead (``copy()`` is the cheap way
to keep the state before a press, for an undo):
:class:`engine.search.pages.SearchPages` does that for an editor's bars and
serialises only when the project is saved. This module keeps no state of its
own between sessions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from engine.library.features import BODY_PARTS, WHOLE_BODY
from engine.search import guided, guided_page, map_press, part_choice, session_state
from engine.search.mark_columns import MarkColumns, by_part, check_parts
from engine.search.filters import SearchFilter
from engine.search.prepared import PreparedColumns
from engine.search.similarity import (
    DEFAULT_MEASURE,
    KERNEL_ROWS,
    MEASURES,
    column_max,
    first_max,
    part_lengths,
    similarity_matrix,
    similarity_rows,
    warm,
)

TAU_DECAY = 19.0 / 20.0


@dataclass(frozen=True)
class Focus:
    """How fast pages narrow from variety to the creator's taste (Settings ▸ Focus).

    ``beta``: None for the paper's eq. 1; otherwise pages are *guided*
    (:mod:`engine.search.guided`): every Search press is read as "the marked move is
    nearer to what I want than the others on the page", and ``beta`` is the
    choice model's sharpness, how firmly each such choice narrows the next
    pages. ``tau_decay``: τ after
    ``k`` presses is ``tau_decay ** k`` (τ₀ = 1: the first page is all
    variety; eq. 1 only). ``music_with_marks``: while anything is marked Good
    the music weight is ``ρ × music_with_marks`` (1 = the paper's constant ρ;
    0 = the marks, not the bar's loudness, decide the page).
    """

    name: str
    beta: float | None = None
    tau_decay: float = TAU_DECAY
    music_with_marks: float = 1.0

    @property
    def guided(self) -> bool:
        return self.beta is not None


# "paper" is exactly the paper's schedule (τ₀ = 1, ×19/20 per press, ρ as set).
# The others are guided pages, from gentle to sharp. The default was chosen by
# ``experiment taste`` on all of ../shared/data/motions (376 segments as cut
# now, 200 simulated creators; docs/search.md has the tables and commands):
# success@5 (seed 0) was 0.92, 0.94 and 0.91 for β = 10, 20 and 40, and 0.92
# for β = 20 with the demo's moves added (556); by search 2 β = 20 tied with
# 40 (0.59) and led on earlier cuts. Eq. 1 ("paper", Eros) found the move in 0.31, random pages in 0.31.
FOCUSES = {
    "paper": Focus("paper"),
    "gentle": Focus("gentle", beta=10.0, music_with_marks=0.0),
    "quick": Focus("quick", beta=20.0, music_with_marks=0.0),
    "instant": Focus("instant", beta=40.0, music_with_marks=0.0),
}
DEFAULT_FOCUS = "quick"
DEFAULT_RHO = 0.5  # eq. 1's weight of the music against the marks, the paper's


def focus_named(name) -> Focus:
    if name not in FOCUSES:
        raise ValueError(f"unknown focus {name!r} (one of {', '.join(FOCUSES)})")
    return FOCUSES[name]

# Rows re-scored exactly in the first round of each lazy greedy step.
_LAZY_START = 64

# Libraries at least this large are worth a ``prepare_search()`` while a page is
# on screen (the editor's rule). Below it the page's columns take at most
# 1.5 ms (numpy: 0.4 ms at 1,000 rows, 1.5 ms at 4,095; a whole press 5-6 ms),
# which no creator feels, while a preparation costs the editor a worker hop and
# a session restore and holds a worker thread. From here on the compiled
# kernel's columns grow with the library: 2 ms at 10,000, 20 ms at 100,000.
PREPARE_ROWS = KERNEL_ROWS


class SearchSession:
    """One bar's relevance-feedback search over a library.

    ``library``: anything with ``ids (N,) int64`` (row → segment id) and
    ``features`` having ``intensity_norm (N,)``, ``mirror_row (N,)`` (-1 for
    none) and what ``measure`` reads (``traj`` for "moves", ``eig_vecs`` and
    ``eig_vals`` for "eros") — e.g. :class:`engine.library.store.Library`. The session
    reads the feature arrays once, at construction; after the library changes,
    rebuild it with ``from_json``.

    ``bar_intensity_norm``: the bar's music intensity normalised to [0, 1].

    ``columns``: the :class:`engine.search.prepared.PreparedColumns` slot that
    :meth:`prepare_search` fills and a press takes from (shared by sessions
    that should share one page's columns, e.g. an editor's bars); by default
    the session's own.

    Attributes (read-only outside this class): ``k`` Search presses so far,
    ``tau``, ``rho``, ``measure``, ``focus`` (a :class:`Focus`), ``page_size``,
    ``shown`` (ids in the order shown), ``good`` and ``bad`` (ids, in the order
    marked), ``page`` (ids on screen), ``pages`` (every page so far, first page
    first), ``reasons`` (why each id of ``page`` is there, see :meth:`reason`).
    """

    def __init__(self, library, bar_intensity_norm: float, *, rho: float = DEFAULT_RHO, page_size: int = 6, exclude=(),
                 measure: str = DEFAULT_MEASURE, focus: str = DEFAULT_FOCUS, columns: PreparedColumns | None = None,
                 filter: SearchFilter | None = None):
        bar = float(bar_intensity_norm)
        if not math.isfinite(bar):
            raise ValueError(f"bar intensity must be a finite number, got {bar_intensity_norm!r}")
        if not 0.0 <= float(rho) <= 1.0:
            raise ValueError(f"rho must be in [0, 1], got {rho!r}")
        if int(page_size) < 1:
            raise ValueError(f"page_size must be at least 1, got {page_size!r}")
        if measure not in MEASURES:
            raise ValueError(f"unknown similarity measure {measure!r} (one of {', '.join(MEASURES)})")
        self.library = library
        self.columns = PreparedColumns() if columns is None else columns
        self.bar_intensity_norm = bar
        self.rho = float(rho)
        self.measure = measure
        self.focus = focus_named(focus)
        self.page_size = int(page_size)
        self.k = 0
        self.tau = 1.0
        self.shown: list[int] = []
        self.good: list[int] = []
        self.bad: list[int] = []
        self.parts: dict[int, str] = {}  # the body part of each Good / Not like this mark not on the whole body
        self.page: list[int] = []
        self.pages: list[list[int]] = []
        self.exclude: list[int] = []
        self._different = False  # True while something_different() picks its page
        self.reasons: dict[int, tuple[str, int | None]] = {}
        # One entry per page: the marks given with the press that made it, and the page.
        self._history: list[dict] = []

        feats = library.features
        self._feats = feats
        self._ids = np.asarray(library.ids, dtype=np.int64).reshape(-1)
        N = len(self._ids)
        sig = feats.traj if measure == "moves" else feats.eig_vecs
        if sig.shape[0] != N or len(feats.intensity_norm) != N:
            raise ValueError("library features are not aligned with library.ids")
        self._sorter = np.argsort(self._ids, kind="stable")
        self._sorted_ids = self._ids[self._sorter]
        mirror = getattr(feats, "mirror_row", None)
        self._mirror_row = np.full(N, -1, np.int64) if mirror is None else np.asarray(mirror, np.int64)
        intensity = np.asarray(feats.intensity_norm, dtype=np.float32)
        self._rel = (1.0 - np.abs(np.float32(bar) - intensity)).astype(np.float32)
        self._min_d = np.ones(N, dtype=np.float32)
        self._max_sim_l = np.zeros(N, dtype=np.float32)
        self._max_sim_n = np.zeros(N, dtype=np.float32)
        self._best_l = np.full(N, -1, dtype=np.int64)  # which good id gave max_sim_l
        self._evidence = np.zeros(N, dtype=np.float32)  # guided pages: V, the sum of every press's comparison
        self._available = np.ones(N, dtype=bool)
        self._pending = np.zeros(0, dtype=np.int64)  # rows of S_n not yet folded into _min_d
        warm(N, measure)  # the compiled kernel, for the presses (the first page does without)
        if len(exclude):
            rows = self.rows_of(exclude)
            self._available[rows] = False
            self.exclude = [int(i) for i in self._ids[rows]]
        self.set_filter(filter)

    # Per-row state a press changes: copied by copy(), replayed by from_json.
    _RUNNING = ("_min_d", "_max_sim_l", "_max_sim_n", "_best_l", "_evidence", "_available", "_pending")
    # During more_like: the page's columns, computed once, shared with its probe (a copy; same page).
    _held_columns: dict | None = None

    def copy(self) -> "SearchSession":
        """An independent session in the same state: pressing either leaves the
        other as it was, and both continue bit for bit as this one would. The
        library, its feature arrays and the ``columns`` slot are shared; the
        running vectors (~25 B a segment) and the lists are copied. This is how
        to keep the state before a press (an undo) without a JSON round trip."""
        twin = object.__new__(type(self))
        twin.__dict__.update(self.__dict__)
        for name in ("shown", "good", "bad", "page", "exclude"):
            setattr(twin, name, list(getattr(self, name)))
        twin.pages = [list(p) for p in self.pages]
        twin.reasons = dict(self.reasons)
        twin.parts = dict(self.parts)
        twin._history = [{k: type(v)(v) for k, v in h.items()} for h in self._history]  # lists, and the parts dict
        for name in self._RUNNING:
            setattr(twin, name, getattr(self, name).copy())
        return twin

    def running_vectors(self) -> dict[str, np.ndarray]:
        """Copies of the per-row state the next page is computed from, by name
        (``min_d``, ``max_sim_l``, ``max_sim_n``, ``best_l``, ``evidence``,
        ``available``, ``pending``): what a restored or copied session must
        reproduce bit for bit (tests, bench)."""
        return {name[1:]: getattr(self, name).copy() for name in self._RUNNING}

    @property
    def nbytes(self) -> int:
        """Bytes of the per-segment arrays this session holds (bench): the running
        vectors (``copy()`` copies them) and the row tables copies share."""
        return sum(a.nbytes for a in self.__dict__.values() if isinstance(a, np.ndarray))

    def built_on(self, library) -> bool:
        """Whether this session reads ``library`` as it is now: the same feature
        arrays (a library re-cut since has new ones; restore the session on it
        with ``from_json(to_json(), library)``)."""
        return library is self.library and library.features is self._feats

    def ids_used(self) -> set[int]:
        """Every segment id the state refers to (shown, marked, excluded, and the
        marks of the whole history): the session fits a library that has them all."""
        out = set(self.shown) | set(self.good) | set(self.bad) | set(self.exclude)
        for h in self._history:
            for ids in h.values():
                out.update(ids)
        return out

    # ----------------------------------------------------------------- rows/ids
    def __len__(self) -> int:
        return len(self._ids)

    def rows_of(self, ids) -> np.ndarray:
        """Library rows of segment ``ids``; ``KeyError`` naming an unknown id."""
        ids = np.asarray(list(ids) if not isinstance(ids, np.ndarray) else ids, dtype=np.int64).reshape(-1)
        if len(ids) and len(self._sorted_ids) == 0:
            raise KeyError(f"segment {int(ids[0])} is not in the library")
        pos = np.clip(np.searchsorted(self._sorted_ids, ids), 0, max(len(self._sorted_ids) - 1, 0))
        bad = self._sorted_ids[pos] != ids if len(ids) else np.zeros(0, bool)
        if np.any(bad):
            raise KeyError(f"segment {int(ids[np.argmax(bad)])} is not in the library")
        return self._sorter[pos]

    @property
    def remaining(self) -> int:
        """How many segments have not been shown (nor excluded) yet."""
        return int(self._available.sum())

    def set_filter(self, f: SearchFilter | None) -> None:
        """Pages from now on come only from what ``f`` lets through (None or
        ``SearchFilter()``: the whole library). Not a press: the page on screen,
        the marks and what was shown stay."""
        self.filter = f if f is not None else SearchFilter()
        self._allowed = self.filter.mask(self.library) if self.filter.restricts else np.ones(len(self._ids), bool)

    @property
    def filter_matches(self) -> int:
        """How many library segments the filter lets through, shown or not."""
        return int(self._allowed.sum())

    @property
    def filter_remaining(self) -> int:
        """How many of those are left to show (0: the next page is empty)."""
        return int((self._available & self._allowed).sum())

    def weights(self) -> tuple[float, float]:
        """``(ρ, τ)`` the next page is scored with: the music weight as the focus
        sets it for the current marks, and τ."""
        if self._different:  # Something different: eq. 1's difference term alone
            return 0.0, 1.0
        return self.rho * (self.focus.music_with_marks if self.good else 1.0), self.tau

    def reason(self, seg_id: int) -> tuple[str, int | None]:
        """Why ``seg_id`` (on the current page) is there: ``("like", good_id)`` when
        its likeness to a Good mark weighed most in its score, ``("music", None)``
        when the match to the bar's loudness did, ``("new", None)`` when its
        difference from everything shown did."""
        return self.reasons.get(int(seg_id), ("new", None))

    # ------------------------------------------------------------------ search
    def first_page(self) -> list[int]:
        """The first page (``k = 0``, ``τ = 1``). Computed once; later calls return it."""
        if self.pages:
            return list(self.pages[0])
        return self._advance({})

    def search(self, good=(), unmark=(), bad=(), unbad=(), parts=None) -> list[int]:
        """One Search press: add ``good`` to ``L`` (remove ``unmark``), add ``bad``
        to ``N`` (remove ``unbad``), ``k += 1``, ``τ ← τ_k``, and return the next
        page of up to ``page_size`` ids. An id marked and unmarked at once ends
        unmarked; marking an id Good takes it out of ``N`` and vice versa.

        ``parts``: ``{id: part}`` (``engine.library.features.BODY_PARTS``) for
        marks of this press on one body part: that mark's ``Sim`` is then on the
        part's links only, in eq. 1's terms and in the guided comparisons alike.
        An id not named is on the whole body; marking an id already marked again
        with another part changes its part."""
        if not self.pages:
            raise RuntimeError("search() before first_page()")
        marks = self._changes(good, unmark, bad, unbad, parts)
        self.k += 1
        return self._advance(marks)

    def more_like(self, seg_id: int, good=(), bad=(), parts=None) -> list[int]:
        """"More like this": one press whose page is ranked with ``seg_id`` as a
        temporary focus, the only Good mark (the page a Search with that one mark
        would show), while the session's marks stay as they are: ``good`` and
        ``bad`` (the page's marks, as for :meth:`search`) join them, and the next
        Search ranks with all of them again. ``seg_id`` itself is not marked
        (``parts`` may name its part for the focus, as the marks')."""
        if not self.pages:
            raise RuntimeError("more_like() before first_page()")
        seg_id = int(seg_id)
        self.rows_of([seg_id])
        marks = self._changes(good, (), bad, (), parts)
        self._held_columns = {}  # both folds below fold the same page: its columns once, for both
        try:
            probe = self.copy()  # the page's Not like this marks count for the focus's page too
            focus_page = probe.search(good=[seg_id], unmark=[i for i in probe.good if i != seg_id], bad=bad,
                                      parts=parts)
            self.k += 1
            self._fold(marks)
        finally:
            del self._held_columns
        self.tau = self.focus.tau_decay ** self.k
        self._record(self.rows_of(focus_page), marks)
        self.reasons = dict(probe.reasons)
        return list(self.page)

    def something_different(self, good=(), bad=(), parts=None) -> list[int]:
        """"Something different": a press whose page is far from all shown for this bar
        (:func:`engine.search.guided.variety_pool`; ``"paper"``: eq. 1 with ρ = 0, τ = 1),
        whatever the marks say. The marks stay: ``good``, ``bad`` (the page's) join
        them (``parts`` as for :meth:`search`). Recorded like a press (``from_json`` replays it)."""
        if not self.pages:
            raise RuntimeError("something_different() before first_page()")
        marks = self._changes(good, (), bad, (), parts)
        self.k += 1
        self._different = True
        try:
            return self._advance(marks)
        finally:
            self._different = False

    def region_page(self, seg_ids, good=(), bad=(), parts=None) -> list[int]:
        """A page from a region of the move map (``seg_ids``, a click's or a lasso's
        moves): a press whose page is spread over the region, the marks kept
        (``good``, ``bad`` join them, ``parts`` as for :meth:`search`; :mod:`engine.search.map_press`)."""
        return map_press.region_page(self, seg_ids, good=good, bad=bad, parts=parts)

    def preference(self) -> np.ndarray:
        """The score that ranks the next page, per library row: ``(N,) float32`` in
        [0, 1], 0 for moves shown already or kept out by the filter
        (:func:`engine.search.map_press.preference`)."""
        return map_press.preference(self)

    def _changes(self, good, unmark, bad, unbad, parts=None) -> dict:
        ids = {name: [int(i) for i in self._ids[self.rows_of(v)]]
               for name, v in (("good", good), ("unmark", unmark), ("bad", bad), ("unbad", unbad))}
        want = check_parts(parts)
        self.rows_of(list(want))
        unmark_set = set(ids["unmark"]) | set(ids["bad"])  # Not like this takes a Good mark away
        unbad_set = set(ids["unbad"]) | set(ids["good"])
        in_l, in_n = set(self.good), set(self.bad)

        def moved(i):  # marked again, on another part: taken out and marked anew
            return want.get(i, WHOLE_BODY) != self.parts.get(i, WHOLE_BODY)
        repart = {i for i in ids["good"] if i in in_l and moved(i)} - set(ids["unmark"])
        repart_n = {i for i in ids["bad"] if i in in_n and moved(i)} - set(ids["unbad"])
        added = [i for i in dict.fromkeys(ids["good"])
                 if (i not in in_l or i in repart) and i not in set(ids["unmark"])]
        added_n = [i for i in dict.fromkeys(ids["bad"])
                   if (i not in in_n or i in repart_n) and i not in set(ids["unbad"])]
        removed = sorted((unmark_set & in_l) | repart)
        removed_n = sorted(((unbad_set & in_n) - set(added_n)) | repart_n)
        on_part = {i: want[i] for i in added + added_n if i in want}
        return {k: v for k, v in (("good", added), ("unmark", removed), ("bad", added_n), ("unbad", removed_n),
                                  ("parts", on_part)) if v}

    def _advance(self, marks: dict) -> list[int]:
        self._fold(marks)
        if self.k:
            self.tau = self.focus.tau_decay ** self.k
        rows = self._pick_page()
        self._record(rows, marks)
        return list(self.page)

    def _update_marks(self, marks: dict) -> None:
        gone = set(marks.get("unmark", ()))
        self.good = [i for i in self.good if i not in gone] + list(marks.get("good", ()))
        gone = set(marks.get("unbad", ()))
        self.bad = [i for i in self.bad if i not in gone] + list(marks.get("bad", ()))
        fresh = set(marks.get("good", ())) | set(marks.get("bad", ()))
        marked = set(self.good) | set(self.bad)
        self.parts = {i: p for i, p in self.parts.items() if i in marked and i not in fresh}
        self.parts.update(marks.get("parts", {}))

    def _part_of_rows(self, ids, parts=None) -> dict[int, str]:
        """``{row: part}`` of the marks ``ids`` not on the whole body (``parts``:
        ``{id: part}``, the session's current parts by default)."""
        parts = self.parts if parts is None else parts
        on = [i for i in ids if i in parts]
        return {int(r): parts[i] for r, i in zip(self.rows_of(on).tolist(), on)}

    def prepare_search(self, parts=()) -> bool:
        """Compute now what the next :meth:`search` needs that depends on the page
        on screen alone: ``Sim`` of every library row against each of the page's
        moves (``(N, len(page)) float32``, 24 B a segment for a page of six; the
        bulk of a press on a large library). The creator looks at a page for
        seconds before pressing Search; the editor calls this on a worker then,
        and the press folds these columns instead of computing them.

        The columns are a function of the feature arrays, the measure and the
        page's rows only, and are kept under exactly that key: a mark, an unmark
        or a session restored from JSON with the same page use them, anything
        else (another page, another library) never does. The program keeps one
        page's columns (preparing another page drops them); a press uses and
        drops them. A press that arrives while they are being computed waits for
        them (at most the rest of this computation, which it would otherwise
        repeat from the start on a machine already busy with it). The press's
        result is bit-identical with and without this call. The columns wait in
        this session's ``columns`` slot. Thread-safe; returns
        whether columns were computed (False: no page, or already prepared).

        ``parts``: body parts the page's marks are on (the editor's toggles):
        on guided pages a press with such a mark also folds the page's columns
        on that part, which are then prepared the same way."""
        rows = self._pending
        if not len(rows):
            return False
        wanted = [WHOLE_BODY] + (sorted(set(parts) - {WHOLE_BODY}) if self.focus.guided else [])
        done = False
        for part in wanted:
            entry = self.columns.begin(self._signature(), self.measure, rows, part)
            if entry is None:
                continue
            sims = None
            try:
                sims = similarity_rows(self._feats, rows, self.measure, part=part)
            finally:
                self.columns.finish(entry, sims)  # None (it raised): a waiting press computes them itself
            done = True
        if self.measure == "moves":  # what a mark on one body part needs, once per library, here rather than at a press
            for part in BODY_PARTS[1:]:
                part_lengths(self._feats, part)
        return done

    def _signature(self) -> tuple:
        """The feature arrays ``Sim`` reads under this session's measure."""
        f = self._feats
        return (f.traj,) if self.measure == "moves" else (f.eig_vecs, f.eig_vals)

    def _page_columns(self, rows: np.ndarray, part: str = WHOLE_BODY) -> np.ndarray:
        """``Sim`` of every library row against ``rows`` (the page being folded):
        the prepared columns when :meth:`prepare_search` made them, else computed
        now by the same call, so both ways give the same bits."""
        held, key = self._held_columns, (part, np.asarray(rows, dtype=np.int64).tobytes())
        if held is not None and key in held:
            return held[key]
        sims = self.columns.take(self._signature(), self.measure, rows, part)
        if sims is None:
            sims = similarity_rows(self._feats, rows, self.measure, part=part)
        if held is not None:
            held[key] = sims
        return sims

    def _fold(self, marks: dict) -> None:
        """Bring ``min_D``, ``max_sim_L``, ``max_sim_N`` and the guided evidence up
        to date: the previous page's picks and the new marks go through the
        library in one pass (and one more per body part the press's marks are on)."""
        self._update_marks(marks)
        added, added_n = list(marks.get("good", ())), list(marks.get("bad", ()))
        N = len(self._ids)
        # A maximum cannot be un-folded: after an unmark it is recomputed over
        # what is left of the set, in the same pass as everything else.
        redo_l, redo_n = bool(marks.get("unmark")), bool(marks.get("unbad"))
        if redo_l:
            self._max_sim_l = np.zeros(N, dtype=np.float32)
            self._best_l = np.full(N, -1, dtype=np.int64)
            added = list(self.good)
        if redo_n:
            self._max_sim_n = np.zeros(N, dtype=np.float32)
            added_n = list(self.bad)
        pending = self._pending
        self._pending = np.zeros(0, dtype=np.int64)
        if self.focus.guided and (redo_l or redo_n):
            self._evidence = self._past_evidence()
        part_of = self._part_of_rows(added + added_n)
        press_parts = set(self._part_of_rows(list(marks.get("good", ())) + list(marks.get("bad", ()))).values())
        choosing = self.rows_of(marks.get("good", ())).tolist() if self.focus.guided else []
        cols = self._press_columns(pending, self.rows_of(added), self.rows_of(added_n), part_of,
                                   press_parts if self.focus.guided else set(), choosing)
        if cols is None:
            return
        p = len(pending)
        if p:
            d = 1.0 - column_max(cols(pending))
            np.minimum(self._min_d, d, out=self._min_d)
        if added:
            arg, best = first_max(cols.pairs([(r, part_of.get(r, WHOLE_BODY)) for r in self.rows_of(added).tolist()]))
            better = best > self._max_sim_l
            self._max_sim_l[better] = best[better]
            self._best_l[better] = np.asarray(added, dtype=np.int64)[arg[better]]
        if added_n:
            best_n = column_max(cols.pairs([(r, part_of.get(r, WHOLE_BODY)) for r in self.rows_of(added_n).tolist()]))
            np.maximum(self._max_sim_n, best_n, out=self._max_sim_n)
        if self.focus.guided and p:
            self._evidence += self._press_evidence(cols, pending, self.rows_of(marks.get("good", ())),
                                                   self.rows_of(marks.get("bad", ())), part_of)

    def _press_columns(self, pending, good_rows, bad_rows, part_of, press_parts, choosing=()) -> MarkColumns | None:
        """The columns a fold needs: the page's (``prepare_search`` may have made
        them), one more for each whole-body mark that is not on the page (a Good
        mark is usually one of the page's moves, so usually none), and per body
        part that marks are on, the part's columns of those marks, and of the
        page's moves too for a part in ``press_parts`` (the press's guided
        comparisons are made on the part). ``choosing``: the press's new Good marks
        (rows); one on a part needs its whole-body column too, for the part's choice
        utility (:mod:`engine.search.part_choice`). None when nothing is needed."""
        marked = np.concatenate([good_rows, bad_rows]).astype(np.int64)
        whole = np.array([r for r in marked.tolist() if r not in part_of], dtype=np.int64)
        if self.measure == "moves":
            whole = np.union1d(whole, [r for r in choosing if r in part_of]).astype(np.int64)
        extra = np.setdiff1d(whole, pending)
        p, e = len(pending), len(extra)
        on_part = {}
        for r in marked.tolist():
            if r in part_of:
                on_part.setdefault(part_of[r], set()).add(r)
        page_parts = sorted(press_parts - {WHOLE_BODY}) if p else []
        if p + e == 0 and not on_part:
            return None
        cols = MarkColumns(len(self._ids))
        if p:
            cols.put(pending, WHOLE_BODY, self._page_columns(pending))
        if e:
            cols.put(extra, WHOLE_BODY, similarity_rows(self._feats, extra, self.measure))
        for part in page_parts:  # the page's own columns on the part, by themselves (prepare_search may have made them)
            cols.put(pending, part, self._page_columns(pending, part))
        for part, rows in on_part.items():
            rest = np.array(sorted(r for r in rows if not cols.has(r, part)), dtype=np.int64)
            if len(rest):
                cols.put(rest, part, similarity_rows(self._feats, rest, self.measure, part=part))
        return cols

    def _press_evidence(self, cols, page, good_rows, bad_rows, part_of) -> np.ndarray:
        """One press's comparisons (:mod:`engine.search.guided`): its new Good marks against the
        page's moves left unmarked, and the page's other moves against its new Not
        like this marks. ``cols(rows, part)``: ``Sim`` on ``part`` against library ``rows``."""
        good_set = set(self.rows_of(self.good).tolist())
        bad_set = set(self.rows_of(self.bad).tolist())
        page = [int(r) for r in page]
        return self._choices(cols, page, [int(r) for r in good_rows], [int(r) for r in bad_rows], good_set, bad_set,
                             part_of)

    def _choices(self, cols, page, good, bad, good_set, bad_set, part_of) -> np.ndarray:
        """The evidence of one press (:func:`engine.search.guided.choice_evidence`), all in
        library rows: the page on screen, its new Good and Not like this marks,
        and the Good and Not like this sets right after it. The marks on one
        body part (``part_of[row]``; the whole body when absent) make one
        comparison, on that part's ``Sim``; a Good mark's, under "moves", by the
        part's own utility (:mod:`engine.search.part_choice`)."""
        beta = self.focus.beta
        v = np.zeros(len(self._ids), dtype=np.float32)
        for part, g in by_part(good, part_of):
            options = list(dict.fromkeys([r for r in page if r not in good_set] + g))
            if part != WHOLE_BODY and self.measure == "moves":  # the part's own utility (docs/decisions/037)
                lengths = part_lengths(self._feats, part)
                u = part_choice.part_utility(cols(options, part), cols(options, WHOLE_BODY), lengths,
                                             lengths[options], beta)
                chosen = [options.index(r) for r in g]
                v += guided.choice_evidence(u, u[:, chosen], 1.0) * guided.marks_weight(len(g))
                continue
            v += guided.choice_evidence(cols(options, part), cols(g, part), beta) * guided.marks_weight(len(g))
        for part, b in by_part(bad, part_of):
            kept = [r for r in page if r not in bad_set]
            v += guided.choice_evidence(cols(list(dict.fromkeys(kept + b)), part), cols(kept, part), beta,
                                        none_option=True)
        return v

    def _past_evidence(self) -> np.ndarray:
        """The evidence of every press so far, replayed from the history, keeping
        only the comparisons whose marks still stand (one pass over the library,
        and one more per body part the marks were on)."""
        good_now, bad_now = set(self.good), set(self.bad)
        presses, L, Nb = [], set(), set()
        for prev, h in zip(self._history, self._history[1:]):
            L = (L - set(h["unmark"]) - set(h["bad"])) | set(h["good"])
            Nb = (Nb - set(h["unbad"]) - set(h["good"])) | set(h["bad"])
            g = [i for i in h["good"] if i in good_now]
            b = [i for i in h["bad"] if i in bad_now]
            if g or b:
                presses.append((prev["page"], g, b, set(L), set(Nb), self._part_of_rows(g + b, h.get("parts", {}))))
        v = np.zeros(len(self._ids), dtype=np.float32)
        if not presses:
            return v
        need = self.rows_of(sorted({i for page, g, b, *_ in presses for i in (*page, *g, *b)}))
        cols = MarkColumns(len(self._ids))
        cols.put(need, WHOLE_BODY, similarity_rows(self._feats, need, self.measure))
        on_part: dict[str, set] = {}
        for page, g, b, _, _, part_of in presses:
            for part in set(part_of.values()):
                on_part.setdefault(part, set()).update(self.rows_of(page).tolist(),
                                                       [r for r, q in part_of.items() if q == part])
        for part, rows in on_part.items():
            rows = np.array(sorted(rows), dtype=np.int64)
            cols.put(rows, part, similarity_rows(self._feats, rows, self.measure, part=part))

        def rows(ids):
            return [int(r) for r in self.rows_of(ids)]

        for page, g, b, L, Nb, part_of in presses:
            v += self._choices(cols, rows(page), rows(g), rows(b), set(rows(L)), set(rows(Nb)), part_of)
        return v

    def _record(self, rows: np.ndarray, marks: dict) -> None:
        # The picks join S_n now; their rows are folded into min_D at the next
        # press, together with that press's marks (one pass instead of two).
        self._available[rows] = False
        if self.focus.guided:  # a mirrored twin counts as seen (see Mirrors above)
            twins = self._mirror_row[np.asarray(rows, dtype=np.int64)]
            self._available[twins[twins >= 0]] = False
        self._pending = np.asarray(rows, dtype=np.int64)
        page = [int(i) for i in self._ids[rows]]
        self.page = page
        self.pages.append(page)
        self.shown.extend(page)
        entry = {"good": [], "unmark": [], "bad": [], "unbad": [], "parts": {}}
        entry.update({k: type(v)(v) for k, v in marks.items()})  # lists, and the parts dict
        entry["page"] = page
        self._history.append(entry)

    def _pick_page(self) -> np.ndarray:
        if self.focus.guided:
            return self._pick_guided_page()
        rho_w, tau_w = self.weights()
        rho, tau = np.float32(rho_w), np.float32(tau_w)
        one = np.float32(1.0)
        coef = (one - rho) * tau
        taste = (one - rho) * (one - tau) * (self._max_sim_l - self._max_sim_n)
        base = rho * self._rel + taste
        page_min = self._min_d.copy()
        bound = base + coef * page_min  # an upper bound of each row's score from here on
        avail = self._available & self._allowed
        bound[~avail] = -np.inf
        # fresh[r] == len(picks): bound[r] is row r's exact score given this page's picks so far.
        fresh = np.zeros(len(bound), dtype=np.int32)
        picks: list[int] = []
        for _ in range(self.page_size):
            if not avail.any():
                break
            if not picks:
                best = int(np.argmax(bound))  # no pick yet on this page: bounds are exact
            else:
                best = self._lazy_argmax(bound, base, coef, page_min, avail, fresh, picks)
            picks.append(best)
            avail[best] = False
            bound[best] = -np.inf
            twin = self._mirror_row[best]
            if twin >= 0:
                avail[twin] = False
                bound[twin] = -np.inf
        self.reasons = {int(self._ids[r]): self._reason_for(r, float(page_min[r])) for r in picks}
        return np.asarray(picks, dtype=np.int64)

    def _pick_guided_page(self) -> np.ndarray:
        """The page that best covers the plausible moves (:func:`engine.search.guided_page.pick_guided_page`)."""
        return guided_page.pick_guided_page(self)

    def _reason_for(self, r: int, page_min: float) -> tuple[str, int | None]:
        """Which of eq. 1's three terms weighed most in row ``r``'s score."""
        rho, tau = self.weights()
        parts = {"music": rho * float(self._rel[r]), "new": (1.0 - rho) * tau * page_min,
                 "like": (1.0 - rho) * (1.0 - tau) * float(self._max_sim_l[r] - self._max_sim_n[r])
                 if self.good else -np.inf}
        kind = max(parts, key=parts.get)
        return kind, (int(self._best_l[r]) if kind == "like" else None)

    def _lazy_argmax(self, bound, base, coef, page_min, avail, fresh, picks) -> int:
        """Exact argmax of eq. 1 given this page's ``picks`` so far.

        Re-scores the rows with the best upper bounds; their best exact score
        ``s*`` then rules out every row whose bound is below it, and the rest
        (bound ≥ ``s*``) are re-scored too, so the winner is exact (ties to the
        lower row). Re-scored rows keep their exact score as their bound."""
        n = len(picks)
        N = len(bound)
        if N > _LAZY_START:
            top = np.argpartition(-bound, _LAZY_START - 1)[:_LAZY_START]
            top = top[avail[top]]
        else:
            top = np.flatnonzero(avail)
        self._rescore(top, bound, base, coef, page_min, fresh, picks)
        s_star = bound[top].max()
        rest = np.flatnonzero(avail & (fresh != n) & (bound >= s_star))
        if len(rest):
            self._rescore(rest, bound, base, coef, page_min, fresh, picks)
        exact = np.where(avail & (fresh == n), bound, -np.inf)
        return int(np.argmax(exact))

    def _rescore(self, rows, bound, base, coef, page_min, fresh, picks) -> None:
        first = self.k == 0  # the first page does not wait for the compiled kernel (similarity.warm)
        if len(rows) > len(bound) // 4:  # many rows: one pass beats gathering them
            sims = similarity_rows(self._feats, picks, self.measure, compiled=not first)[rows]
        else:
            sims = similarity_matrix(self._feats, rows, picks, self.measure, compiled=not first)
        exact_min = np.minimum(page_min[rows], 1.0 - sims.max(axis=1))
        page_min[rows] = exact_min
        bound[rows] = base[rows] + coef * exact_min
        fresh[rows] = len(picks)

    # -------------------------------------------------------------- JSON state
    def to_json(self) -> dict:
        """The whole state as plain JSON (:func:`engine.search.session_state.state_to_json`)."""
        return session_state.state_to_json(self)

    @classmethod
    def from_json(cls, d: dict, library, *, columns: PreparedColumns | None = None) -> "SearchSession":
        """Rebuild a session saved by :meth:`to_json` on ``library``
        (:func:`engine.search.session_state.session_from_json`)."""
        return session_state.session_from_json(cls, d, library, columns=columns)
