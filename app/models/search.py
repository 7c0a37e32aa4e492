"""The editor's side of the bars' searches: what the views and commands ask of them.

:class:`BarSearches` (``ProjectModel.searches``) keeps the bars' searches in an
:class:`engine.search.pages.SearchPages` (the document's state: set through
``ProjectModel.set_session``, saved with the project) and derives what the
views show from it: a bar's page, its marks and reasons, the first page of a
bar never searched (computed once per bar, library, grid and settings), and
the jobs that compute a press or prepare the next one on a worker.

A bar's search is an immutable :class:`engine.search.pages.BarSearch`: a press
makes a new one from a copy of the live session, so the entry before it is
what the undo command keeps and puts back. Nothing here goes through JSON;
that happens only when the project is saved (``ProjectModel.document``).
"""
from __future__ import annotations

from typing import Optional

from engine.library.features import BODY_PARTS, WHOLE_BODY
from engine.search.filters import SearchFilter, routines
from engine.search.pages import BarSearch, SearchPages
from engine.search import session as search_session

PAGE_SIZE = 6


class BarSearches:
    """The bars' searches of a :class:`app.models.project.ProjectModel` and what is derived from them."""

    def __init__(self, model, default_settings: dict):
        self.model = model
        self._defaults = default_settings  # the measure and focus of a project that names none
        self.pages = SearchPages()
        self._first: dict[int, BarSearch] = {}  # derived first pages (not state)
        self._reasons: tuple = (None, {})  # the entry whose reasons were asked for last, and them
        self._library_ids: tuple = (None, frozenset())  # (library, revision) and its segment ids
        self._routines: tuple = (None, [])  # (library, revision) and its routines
        self._matches: tuple = (None, 0)  # (library, revision, filter) and how many segments it lets through

    def forget_derived(self) -> None:
        """The library, song, grid or settings changed: first pages are derived again."""
        self._first.clear()

    # ------------------------------------------------------------------ reading
    def live(self, bar: int) -> Optional[BarSearch]:
        """The bar's search, or None when it has none, or when it names moves the
        library no longer has (Fix tempo… re-cut their take): the bar then shows
        a first page again, and an undo of the re-cut brings the search back,
        because the stored entry itself is kept."""
        e = self.pages.get(bar)
        library = self.model.library
        if e is None or library is None:
            return e
        key = (library, self.model.revision("library"))
        if self._library_ids[0] != key:
            self._library_ids = (key, frozenset(int(i) for i in library.ids))
        return e if e.ids() <= self._library_ids[1] else None

    def page(self, bar: int) -> list[int]:
        """The candidates shown for a bar: its stored page, or the derived first page."""
        e = self.live(bar)
        return e.page if e is not None else self.first_entry(bar).page

    def marks(self, bar: int) -> list[int]:
        e = self.live(bar)
        return e.marks if e is not None else []

    def bad_marks(self, bar: int) -> list[int]:
        """The current page's "Not like this" marks, given at the next Search."""
        e = self.live(bar)
        return e.bad if e is not None else []

    def part(self, bar: int, seg_id: int) -> str:
        """The body part the bar's candidate ``seg_id`` is marked on
        (``engine.library.features.BODY_PARTS``; "whole" unless the creator chose one)."""
        e = self.live(bar)
        return e.part(seg_id) if e is not None else WHOLE_BODY

    def reasons(self, bar: int) -> dict[int, tuple[str, Optional[int]]]:
        """Why each candidate of the bar's page is there: ``{id: ("like", good_id) |
        ("music", None) | ("new", None)}`` (``SearchSession.reason``)."""
        e = self.live(bar) or self._first.get(bar)
        if e is None or self.model.library is None:
            return {}
        if self._reasons[0] is not e:
            try:
                got = e.reasons(self.model.library, self.pages.columns)
            except Exception:  # a session the library no longer fits: no reasons, the page still shows
                got = {}
            self._reasons = (e, got)
        return dict(self._reasons[1])

    def cached_page(self, bar: int) -> Optional[list[int]]:
        """The bar's page if it is known without searching (stored or already derived), else None."""
        e = self.live(bar) or self._first.get(bar)
        return None if e is None else e.page

    def measure_and_focus(self) -> tuple[str, str]:
        """``(similarity, focus)`` new searches use."""
        s, d = self.model.settings, self._defaults
        return str(s.get("similarity", d["similarity"])), str(s.get("focus", d["focus"]))

    # ------------------------------------------------------------------ first pages
    def first_entry(self, bar: int) -> BarSearch:
        """The search of a bar showing its first page, unmarked (computed once
        per bar, library, grid and settings)."""
        e = self._first.get(bar)
        if e is None:
            key, job = self.first_entry_job(bar)
            e = self._first[bar] = job()
        return e

    def first_entry_job(self, bar: int):
        """``(key, job)``: ``job()`` derives the bar's first page from what it was
        given only (worker thread); hand its result to ``put_first_entry(bar, key,
        entry)``. The one place a bar's first page is derived."""
        m = self.model
        library, intensity, rho = m.library, float(m.song.bar_intensity_norm[bar]), float(m.settings["rho"])
        measure, focus = self.measure_and_focus()
        # The key holds the library and song themselves, not their id()s: a
        # song freed while the job runs can leave its address to the next one.
        key = (library, m.song, rho, measure, focus)
        pages = self.pages

        def job(progress=None):
            return pages.first(library, intensity, rho=rho, page_size=PAGE_SIZE, measure=measure, focus=focus)

        return key, job

    def put_first_entry(self, bar: int, key, entry: BarSearch) -> None:
        """Keep a first page computed by ``first_entry_job`` unless the library,
        grid or settings changed since."""
        m = self.model
        library, song, rho, measure, focus = key
        if (library is not m.library or song is not m.song or rho != float(m.settings["rho"])
                or (measure, focus) != self.measure_and_focus() or bar >= m.n_bars):
            return
        self._first.setdefault(bar, entry)
        m.pageReady.emit(bar)

    # ------------------------------------------------------------------ edits
    def entry_with_mark(self, bar: int, seg_id: int, good: bool,
                        kind: str = "good") -> tuple[Optional[BarSearch], BarSearch]:
        """(before, after) searches for marking ``seg_id`` (``kind`` "good", or
        "bad" for Not like this) or taking the mark away. A move is never both:
        marking it one way takes the other mark away."""
        before = self.pages.get(bar)
        start = self.live(bar) or self.first_entry(bar)
        seg_id = int(seg_id)
        lists = {"good": start.marks, "bad": start.bad}
        other = "bad" if kind == "good" else "good"
        lists[kind] = [m for m in lists[kind] if m != seg_id] + ([seg_id] if good else [])
        if good:
            lists[other] = [m for m in lists[other] if m != seg_id]
        return before, start.with_marks(lists["good"], lists["bad"])

    def entry_with_part(self, bar: int, seg_id: int, part: str) -> tuple[Optional[BarSearch], BarSearch]:
        """(before, after) searches for putting candidate ``seg_id``'s mark on
        ``part`` (the whole body, the arms and upper body, or the legs and hips):
        the next Search weighs ``Sim`` on that part for its Good or ✕ mark."""
        if part not in BODY_PARTS:
            raise ValueError(f"unknown body part {part!r}")
        before = self.pages.get(bar)
        start = self.live(bar) or self.first_entry(bar)
        return before, start.with_part(int(seg_id), part)

    def compute_search(self, bar: int, more_like: Optional[int] = None, different: bool = False,
                       filter: Optional[SearchFilter] = None) -> tuple[Optional[BarSearch], BarSearch]:
        """(before, after) searches for one Search press on ``bar``: the current
        page's marks are given as feedback and the next page is drawn."""
        before, job = self.search_job(bar, more_like=more_like, different=different, filter=filter)
        return before, job()

    def search_job(self, bar: int, more_like: Optional[int] = None, different: bool = False,
                   filter: Optional[SearchFilter] = None, region=None):
        """``(before, job)`` for one Search press: ``before`` is the bar's search
        now (what an undo puts back, even a search set aside); ``job()`` makes
        the search after the press from a copy of the live session, so it can
        run on a worker thread (the library is thread-safe). The page's Good and
        Not like this marks are given as feedback; with ``more_like`` the press
        is "More like this": that move becomes the only Good mark; with
        ``different``, "Something different": a page far from all shown; with
        ``filter`` the press sets the bar's filter first (``SearchFilter()``
        clears it), and its page is the first drawn under it.; with ``region``
        (segment ids, from the move map), a page from those moves."""
        before = self.pages.get(bar)
        start = self.live(bar) or self.first_entry(bar)
        library, pages = self.model.library, self.pages

        def job(progress=None):
            return pages.press(start, library, more_like=more_like, different=different, filter=filter,
                               region=region)

        return before, job

    def prepare_search_job(self, bar: Optional[int]):
        """``(key, job)`` computing ahead, on a worker, the part of ``bar``'s next
        Search press that depends on its page alone (``SearchPages.prepare``);
        None when nothing is worth it: no page known yet, an empty page, or a
        library of fewer than ``engine.search.session.PREPARE_ROWS`` segments
        (there the columns take ~1 ms). ``key`` names what is prepared: the same
        key, the same columns."""
        m = self.model
        if (bar is None or not m.ready or not 0 <= bar < m.n_bars
                or len(m.library) < search_session.PREPARE_ROWS):  # read now: a test sets it
            return None
        e = self.live(bar) or self._first.get(bar)
        if e is None or not e.page:
            return None
        library, pages = m.library, self.pages
        # the body parts the page's marks are on: their columns are prepared too (guided pages)
        parts = tuple(sorted(set(e.given_parts().values())))
        key = (library, m.revision("library"), e.measure, tuple(e.page), parts)

        def job(progress=None):
            # After a project was opened this also restores the bar's session
            # (a replay of its history), once: the entry keeps it for the press.
            pages.prepare(e, library)

        return key, job

    # ------------------------------------------------------------------ filters
    def filter(self, bar: Optional[int]) -> SearchFilter:
        """The filter the bar's pages are drawn under (``SearchFilter()``: none)."""
        e = self.live(bar) if bar is not None else None
        return e.filter if e is not None else SearchFilter()

    def routines(self) -> list[tuple[int, ...]]:
        """The library's routines (take ids danced together; a take alone is its own)."""
        library = self.model.library
        if library is None:
            return []
        key = (library, self.model.revision("library"))
        if self._routines[0] != key:
            self._routines = (key, routines(library))
        return list(self._routines[1])

    def make_filter(self, takes=None, *, whole_routines: bool = False, bpm_min: Optional[float] = None,
                    bpm_max: Optional[float] = None, mirrored: Optional[bool] = None) -> SearchFilter:
        """The filter of the Library panel's choices: ``takes`` (ids; None or empty:
        every take), widened to their whole routines, a tempo range (BPM, either
        end open) and a mirror choice (None: both). ``ValueError`` for an empty range."""
        chosen = None
        if takes:
            chosen = {int(t) for t in takes}
            if whole_routines:
                chosen = set().union(*[set(g) for g in self.routines() if chosen & set(g)], chosen)
        return SearchFilter(takes=chosen, bpm_min=bpm_min, bpm_max=bpm_max, mirrored=mirrored)

    def filter_matches(self, f: SearchFilter) -> int:
        """How many of the library's segments ``f`` lets through."""
        library = self.model.library
        if library is None:
            return 0
        if not f.restricts:
            return len(library)
        key = (library, self.model.revision("library"), f)
        if self._matches[0] != key:
            self._matches = (key, int(f.mask(library).sum()))
        return self._matches[1]

    def filter_summary(self, bar: Optional[int]) -> Optional[dict]:
        """What the bar's filter keeps, in plain values for the views to word, or
        None when the bar has none: ``{"takes": [take paths] | None, "bpm_min",
        "bpm_max", "mirrored", "segments": count | None, "matches": segments it
        lets through}``."""
        f = self.filter(bar)
        library = self.model.library
        if not f.restricts or library is None:
            return None
        paths = {t.id: t.path for t in library.takes}
        return {"takes": None if f.takes is None else [paths[t] for t in sorted(f.takes) if t in paths],
                "bpm_min": f.bpm_min, "bpm_max": f.bpm_max, "mirrored": f.mirrored,
                "segments": None if f.segments is None else len(f.segments), "matches": self.filter_matches(f)}
