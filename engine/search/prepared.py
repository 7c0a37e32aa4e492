"""Columns of ``Sim`` computed ahead of a Search press (``SearchSession.prepare_search``).

Most of a press on a large library is ``Sim`` of every library row against the
page's own moves, which depends on nothing but the page. While the page is on
screen those columns can be computed on a worker; the press then takes them
instead of computing them. :class:`PreparedColumns` is the slot they wait in.

The slot is an object, not a module global: a session uses the slot it was
given (``SearchSession(..., columns=...)``; a session made without one gets a
slot of its own), its copies share it, and :class:`engine.search.pages.SearchPages`
gives one slot to every session of its bars, so that an editor keeps at most
one page's columns (``N × 6`` float32) whatever the number of bars searched.

Columns are kept under exactly what they are a function of: the feature arrays
(by identity, not kept alive by the slot), the measure, the page's rows and the
body part (``engine.library.features.BODY_PARTS``: the whole body, or the part a
mark on the page is on). A press finds them only under that key, so another
page, another library or another measure never uses them, and the press
computes them by the same call otherwise: a prepared press and a cold one give
the same bits. The slot holds one page's columns, on the whole body and on each
part prepared for it; preparing another page drops them all.
"""
from __future__ import annotations

import threading
import weakref

import numpy as np


class _Entry:
    """One page's columns being computed or ready."""

    def __init__(self, arrays, measure: str, rows: np.ndarray, part: str = "whole"):
        self.arrays = tuple(weakref.ref(a) for a in arrays)  # not kept alive by this
        self.measure = measure
        self.part = part
        self.rows = np.array(rows, dtype=np.int64)
        self.ready = threading.Event()
        self.sims = None  # (N, len(rows)) once ready; None when it failed or was taken

    def fits(self, arrays, measure: str, rows, part: str = "whole") -> bool:
        return self.part == part and self.same_page(arrays, measure, rows)

    def same_page(self, arrays, measure: str, rows) -> bool:
        return (self.measure == measure and len(self.arrays) == len(arrays)
                and all(r() is a for r, a in zip(self.arrays, arrays)) and np.array_equal(self.rows, rows))


class PreparedColumns:
    """The one page whose columns were computed ahead, for the sessions sharing this slot.

    Only the page on screen is worth preparing, so the slot holds at most one
    page's columns. It holds an entry from the moment its computation starts
    (so that a press can wait for it) to the moment a press takes it; the
    columns are only handed out once complete. Thread-safe."""

    def __init__(self):
        self._lock = threading.Lock()
        self._entries: dict[str, _Entry] = {}  # by body part, all of one page

    def begin(self, arrays, measure: str, rows, part: str = "whole"):
        """A new entry for these columns (on ``part``), replacing any other
        page's; None when the slot already holds (or is computing) exactly
        these. Hand the entry's result to :meth:`finish`."""
        with self._lock:
            e = self._entries.get(part)
            if e is not None and e.fits(arrays, measure, rows, part) and (not e.ready.is_set() or e.sims is not None):
                return None
            if any(not o.same_page(arrays, measure, rows) for o in self._entries.values()):
                self._entries.clear()
            e = self._entries[part] = _Entry(arrays, measure, rows, part)
            return e

    def finish(self, entry, sims) -> None:
        """The columns of ``entry`` (from :meth:`begin`), or None when computing them failed."""
        with self._lock:
            if self._entries.get(entry.part) is entry:
                entry.sims = sims
                if sims is None:
                    del self._entries[entry.part]
        entry.ready.set()  # whoever waits looks again: done, failed, or replaced meanwhile

    def take(self, arrays, measure: str, rows, part: str = "whole"):
        """The prepared columns ``(N, len(rows)) float32`` for ``rows`` (on
        ``part``), dropped from the slot; None when there are none (the caller
        computes them). Waits for a computation of exactly these columns that is under way."""
        with self._lock:
            e = self._entries.get(part)
            if e is None or not e.fits(arrays, measure, rows, part):
                return None
        e.ready.wait()
        with self._lock:
            if self._entries.get(part) is not e or e.sims is None:  # failed, replaced or taken by another press
                return None
            sims, e.sims = e.sims, None
            del self._entries[part]
        return sims

    def clear(self) -> None:
        """Drop whatever is held (a computation under way finishes into nothing)."""
        with self._lock:
            self._entries.clear()

    @property
    def holding(self) -> int:
        """Bytes of prepared columns held now (tests, bench)."""
        with self._lock:
            return sum(int(e.sims.nbytes) for e in self._entries.values() if e.sims is not None)
