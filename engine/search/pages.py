"""The live search of each bar, as an editor (or a script) keeps it.

A :class:`BarSearch` is one bar's search: its :class:`SearchSession`, the page
on screen and the Good / Not like this marks given on that page so far (the
next press hands them to the session). It is a value: once made, neither it
nor its session changes. A press makes a new one from a :meth:`SearchSession.copy`
of the session, so the value before the press is still whole, and an undo
puts it back as it was, vectors and all: no JSON, no replay.

:class:`SearchPages` holds the bars' values and the one
:class:`engine.search.prepared.PreparedColumns` slot their sessions share
(``prepare()`` fills it while a page is on screen, the press takes it; a
prepared press gives the same bits as a cold one). It serialises only when
asked (``to_json``, for a project file) and restores lazily (``from_json``:
the history is replayed the first time a bar's session is needed, once).

Memory: a live session holds its running vectors, ~25 bytes a segment (2.5 MB
at 100,000 segments). The bars' current values stay live; of the values
:class:`SearchPages` made or replaced (first pages, the values an undo can put
back) only the last ``keep_live`` do, the older ones are released to their
JSON state (:meth:`BarSearch.release`) and restored by a replay if an undo or
a press needs them again: a first page's in well under a millisecond, a
search's in a pass over the library per press.
"""
from __future__ import annotations

import copy
import threading
from collections import deque
from typing import Iterable, Optional

from engine.library.features import WHOLE_BODY
from engine.search.mark_columns import check_parts, parts_to_json
from engine.search.filters import SearchFilter
from engine.search.prepared import PreparedColumns
from engine.search.session import SearchSession
from engine.search.session_state import saved_reasons


class BarSearch:
    """One bar's search: a session, its page, and the page's marks not yet given.

    Made by :class:`SearchPages` (a first page, a press) or read from a project
    file (:meth:`from_json`, the session restored on first use). Read-only:
    ``page``, ``marks`` (Good), ``bad`` (Not like this) are copies; ``k`` and
    ``good`` are the session's presses and Good set (the marks already given).
    ``parts``: the body part (``engine.library.features.BODY_PARTS``) each of
    the page's candidates is set to, for its mark, when not the whole body."""

    def __init__(self, session: Optional[SearchSession], page: Iterable[int], marks: Iterable[int] = (),
                 bad: Iterable[int] = (), *, state: Optional[dict] = None, parts=None):
        if session is None and state is None:
            raise ValueError("a bar's search needs a session or its saved state")
        self._session = session
        self._state = state  # the session's JSON, once asked for (or as read from a file)
        self._page = tuple(int(i) for i in page)
        self._marks = tuple(int(i) for i in marks)
        self._bad = tuple(int(i) for i in bad)
        self._parts = tuple(check_parts(parts).items())  # ((id, part), ...), whole-body ones left out
        self._lock = threading.Lock()  # a press and a preparation may restore it at once, on workers

    # ------------------------------------------------------------------ reading
    @property
    def page(self) -> list[int]:
        return list(self._page)

    @property
    def marks(self) -> list[int]:
        return list(self._marks)

    @property
    def bad(self) -> list[int]:
        return list(self._bad)

    @property
    def parts(self) -> dict[int, str]:
        """``{id: part}`` of the page's candidates whose mark is on one body part."""
        return dict(self._parts)

    def part(self, seg_id: int) -> str:
        """The body part ``seg_id``'s mark is on (the whole body unless set)."""
        return dict(self._parts).get(int(seg_id), WHOLE_BODY)

    @property
    def k(self) -> int:
        """Search presses so far (0: the first page)."""
        return int(self._session.k if self._session is not None else self._state.get("k", 0))

    @property
    def measure(self) -> str:
        """The similarity measure the session was started with."""
        return str(self._session.measure if self._session is not None else self._state.get("measure", "eros"))

    @property
    def filter(self) -> SearchFilter:
        """The filter the bar's next pages are drawn under (``SearchFilter()``: none)."""
        if self._session is not None:
            return self._session.filter
        return SearchFilter.from_json(self._state.get("filter"))

    @property
    def good(self) -> list[int]:
        """The session's Good set: the marks given with earlier presses."""
        return [int(i) for i in (self._session.good if self._session is not None else self._state.get("good", []))]

    def ids(self) -> set[int]:
        """Every segment id this search refers to (page, marks and the session's
        whole history): it fits a library that has them all."""
        out = set(self._page) | set(self._marks) | set(self._bad)
        if self._session is not None:
            return out | self._session.ids_used()
        s = self._state
        lists = [s.get(k, []) for k in ("shown", "good", "bad", "page", "exclude")] + list(s.get("pages", []))
        lists += [h.get(k, []) for h in s.get("history", []) for k in ("good", "unmark", "bad", "unbad", "page")]
        return out | {int(i) for lst in lists for i in lst}

    def reasons(self, library=None, columns: Optional[PreparedColumns] = None) -> dict:
        """Why each move of the page is there (``SearchSession.reason``): from the
        live session, or as saved with the state; a state saved without them
        (older files) is restored on ``library`` to ask it."""
        if self._session is None:
            got = saved_reasons(self._state)
            if got is not None or library is None:
                return got or {}
        s = self.session(library, columns) if library is not None else self._session
        return {i: s.reason(i) for i in self._page}

    def with_marks(self, marks: Iterable[int], bad: Iterable[int]) -> "BarSearch":
        """The same search with the page's marks replaced (the session is shared: neither changes)."""
        return BarSearch(self._session, self._page, marks, bad, state=self._state, parts=self._parts)

    def with_part(self, seg_id: int, part: str) -> "BarSearch":
        """The same search with candidate ``seg_id``'s mark on ``part`` (the session is shared)."""
        parts = dict(self._parts)
        parts[int(seg_id)] = part
        return BarSearch(self._session, self._page, self._marks, self._bad, state=self._state,
                         parts=check_parts(parts))

    def given_parts(self) -> dict[int, str]:
        """The parts of the page's marks, as a press gives them (candidates not marked are left out)."""
        marked = set(self._marks) | set(self._bad)
        return {i: p for i, p in self._parts if i in marked}

    # ------------------------------------------------------------------ the session
    def session(self, library, columns: Optional[PreparedColumns] = None) -> SearchSession:
        """The live session, read-only (press a :meth:`SearchSession.copy`), built
        on ``library`` as it is now: restored from the saved state the first time
        (or when the library was re-cut since), then kept."""
        with self._lock:
            s = self._session
            if s is None or not s.built_on(library):
                if self._state is None:
                    self._state = s.to_json()
                s = self._session = SearchSession.from_json(self._state, library, columns=columns)
            return s

    @property
    def is_live(self) -> bool:
        """Whether the session is in memory (else it is restored when needed)."""
        return self._session is not None

    def release(self) -> None:
        """Drop the live session, keeping its JSON state: the value is unchanged,
        its session is restored (a replay) when next needed."""
        with self._lock:
            if self._session is not None:
                if self._state is None:
                    self._state = self._session.to_json()
                self._session = None

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> dict:
        """``{"session": SearchSession JSON, "page", "marks", "bad"}``, the project
        file's entry for the bar (the session is serialised once, then remembered)."""
        with self._lock:
            if self._state is None:
                self._state = self._session.to_json()
            state = copy.deepcopy(self._state)
        out = {"session": state, "page": list(self._page), "marks": list(self._marks), "bad": list(self._bad)}
        if self._parts:  # written only when set: a file without it reads as all whole body
            out["parts"] = parts_to_json(dict(self._parts))
        return out

    @classmethod
    def from_json(cls, d: dict) -> "BarSearch":
        """A bar's entry as :meth:`to_json` wrote it (and a project reader
        validated it); the session itself is restored when first needed."""
        return cls(None, d["page"], d.get("marks", []), d.get("bad", []), state=copy.deepcopy(d["session"]),
                   parts=d.get("parts"))


class SearchPages:
    """The search of each bar, by bar number, and the prepared columns they share.

    ``first()``, ``press()`` and ``prepare()`` only read their arguments and the
    shared slot, so they may run on worker threads; ``get``/``put``/``replace``
    are for the owner's thread. ``keep_live``: how many values out of the
    table (first pages, values replaced) keep their sessions live."""

    def __init__(self, keep_live: int = 16):
        self._bars: dict[int, BarSearch] = {}
        self.columns = PreparedColumns()
        self.keep_live = int(keep_live)
        self._out: deque = deque()  # values made or replaced, oldest first: released beyond keep_live
        self._out_lock = threading.Lock()  # first() runs on workers

    # ------------------------------------------------------------------ the bars
    def get(self, bar: int) -> Optional[BarSearch]:
        return self._bars.get(int(bar))

    def put(self, bar: int, entry: Optional[BarSearch]) -> None:
        """Set a bar's search (None: the bar has none, it shows a first page)."""
        old = self._bars.pop(int(bar), None)
        if entry is not None:
            self._bars[int(bar)] = entry
        if old is not None and old is not entry:
            self._set_aside(old)

    def _set_aside(self, entry: BarSearch) -> None:
        """``entry`` left the table or was made outside it: keep its session live
        while it is among the last ``keep_live`` such values, then release it
        (unless it is a bar's current value again by then)."""
        with self._out_lock:
            self._out.append(entry)
            old = [self._out.popleft() for _ in range(max(0, len(self._out) - self.keep_live))]
        current = {id(e) for e in tuple(self._bars.values())}  # one C call: safe against the owner's put
        for e in old:
            if id(e) not in current:
                e.release()

    def all(self) -> dict[int, BarSearch]:
        """Every bar's search (a new dict; the values are immutable)."""
        return dict(self._bars)

    def replace(self, entries: dict) -> None:
        """Every bar's search at once (a beat-grid change, its undo, a project opened)."""
        self._bars = {int(k): v for k, v in entries.items()}

    # ------------------------------------------------------------------ searching
    def first(self, library, bar_intensity_norm: float, *, rho: float, page_size: int, measure: str,
              focus: str, filter: Optional[SearchFilter] = None) -> BarSearch:
        """A new search's first page, unmarked (drawn under ``filter``, if given)."""
        s = SearchSession(library, bar_intensity_norm, rho=rho, page_size=page_size, measure=measure, focus=focus,
                          columns=self.columns, filter=filter)
        entry = BarSearch(s, s.first_page())
        self._set_aside(entry)
        return entry

    def press(self, entry: BarSearch, library, *, more_like: Optional[int] = None,
              different: bool = False, filter: Optional[SearchFilter] = None,
              region: Optional[Iterable[int]] = None) -> BarSearch:
        """One Search press on ``entry`` (left as it is): its page's Good and Not
        like this marks are given; with ``more_like`` that move is the next page's
        temporary focus (``SearchSession.more_like``: the marks stay); with
        ``different`` the next page is far from everything shown for the bar
        (``SearchSession.something_different``: the marks stay); with ``region``
        (segment ids: a click or a lasso on the move map) the next page is spread
        over those moves (``SearchSession.region_page``: the marks stay); the next
        page comes unmarked. With ``filter`` the press first sets the bar's filter
        (``SearchSession.set_filter``; ``SearchFilter()`` clears it; None keeps
        the one it has): the next page and those after come from what it lets
        through. The move map restricts a press to its selection with
        ``filter=SearchFilter.only_segments(ids)``."""
        if (different, more_like is not None, region is not None).count(True) > 1:
            raise ValueError("a press is one of More like this, Something different or a page from the map")
        s = entry.session(library, self.columns).copy()
        parts = entry.given_parts()
        if filter is not None:
            s.set_filter(filter)
        if region is not None:
            page = s.region_page(list(region), good=entry.marks, bad=entry.bad, parts=parts)
        elif different:
            page = s.something_different(good=entry.marks, bad=entry.bad, parts=parts)
        elif more_like is not None:
            if entry.part(more_like) != WHOLE_BODY:
                parts[int(more_like)] = entry.part(more_like)
            page = s.more_like(int(more_like), good=entry.marks, bad=entry.bad, parts=parts)
        else:
            page = s.search(good=entry.marks, bad=entry.bad, parts=parts)
        return BarSearch(s, page)

    def prepare(self, entry: BarSearch, library) -> bool:
        """Compute ahead what the next press on ``entry`` needs of its page alone
        (``SearchSession.prepare_search``); whether anything was computed."""
        s = entry.session(library, self.columns)
        parts = set(entry.given_parts().values())  # the body parts the page's marks are on
        return s.prepare_search(parts=parts) if parts else s.prepare_search()

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> dict:
        """``{"<bar>": BarSearch JSON}``, sorted by bar: what a project file keeps."""
        return {str(k): self._bars[k].to_json() for k in sorted(self._bars)}

    def load_json(self, d: Optional[dict]) -> None:
        """Every bar's search from ``to_json``'s output (validated); the sessions
        are restored when first used."""
        self.replace({int(k): BarSearch.from_json(v) for k, v in (d or {}).items()})
