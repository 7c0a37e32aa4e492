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
  but once one is picked for a page, its twin is barred from that page only.
- **Exhaustion.** When fewer than ``page_size`` unshown segments remain the
  page holds what is left; once none remain, pages are empty (``k`` and ``τ``
  still advance with every press).
- **Ties** go to the lower library row (what ``np.argmax`` does).
- **Beyond the paper** (schema 2): ``measure`` chooses ``Sim``
  (``engine.similarity.MEASURES``; the paper's is ``"eros"``); ``focus``
  (``FOCUSES``) the τ schedule and how much the music weighs once something is
  marked; ``bad`` marks ("Not like this", ``N``) enter Φ as
  ``(1 − τ)·(max_{l∈L} Sim(m, l) − max_{b∈N} Sim(m, b))``, so they push pages
  away from those moves. With ``measure="eros"``, ``focus="paper"`` and no bad
  marks every page is the paper's eq. 1 exactly.
- ``exclude`` ids are never offered (the figure-4 simulation hides its target
  this way); they are not part of ``S_n``.

Efficiency: the session keeps, per library row, the running
``min_D (N,)`` against ``S_n`` and ``max_sim_L (N,)`` against ``L``. At the
next press the previous page's picks are folded into ``min_D`` and that
press's new good marks into ``max_sim_L``, together, in one pass over the
feature arrays (``similarity_rows``). Within
a page the greedy step is a *lazy* greedy: the score with last page's
``min_D`` is an upper bound (adding picks can only lower a minimum), so only
the rows whose bound reaches the best exact score found are re-scored against
this page's picks.
The result is exactly the argmax of eq. 1 over all candidates; a page costs a
few passes over O(N·K·D) memory and no N×N matrix ever exists.

State is plain JSON (``to_json``/``from_json``); the history of pages and
marks is kept so a restored session rebuilds bit-identical running vectors
(by replaying the same folds) and therefore gives the same next page. States
recently produced by ``to_json`` are restored from an in-memory cache of their
vectors instead of a replay (same result, no pass over the library).
"""
from __future__ import annotations

import json
import math
import threading
import weakref
from collections import OrderedDict

import numpy as np

from dataclasses import dataclass

from .errors import InputError
from .similarity import DEFAULT_MEASURE, MEASURES, similarity_matrix, similarity_rows

TAU_DECAY = 19.0 / 20.0
FORMAT = "furitsuke-search-session"
SCHEMA_VERSION = 2  # 2: measure, focus, "Not like this" marks; 1 = Eros, paper focus, no bad marks


@dataclass(frozen=True)
class Focus:
    """How fast pages narrow from variety to the creator's taste (Settings ▸ Focus).

    ``tau_decay``: τ after ``k`` presses is ``tau_decay ** k`` (τ₀ = 1: the
    first page is all variety). ``music_with_marks``: while anything is marked
    Good the music weight is ``ρ × music_with_marks`` (1 = the paper's
    constant ρ), so that the marks, not the bar's loudness, decide the page.
    """

    name: str
    tau_decay: float
    music_with_marks: float
    # Whether Good marks count among the shown segments that new candidates must
    # differ from (the paper: yes). No: only shown segments left unmarked push
    # candidates away, so the marked move's neighbours are not held back for
    # being near it, and the moves passed over act as quiet "not like this".
    variety_from_marks: bool = True
    tau_floor: float = 0.0  # τ never falls below this once something is marked


# "paper" is exactly the paper's schedule (τ₀ = 1, ×19/20 per press, ρ as set).
# The default was chosen by ``experiment taste`` (docs/search.md has the table).
FOCUSES = {
    "paper": Focus("paper", TAU_DECAY, 1.0),
    "gentle": Focus("gentle", 0.6, 0.5, False, 0.5),
    "quick": Focus("quick", 0.3, 0.0, False, 0.4),
    "instant": Focus("instant", 0.0, 0.0, False, 0.0),
}
DEFAULT_FOCUS = "quick"


def focus_named(name) -> Focus:
    if name not in FOCUSES:
        raise ValueError(f"unknown focus {name!r} (one of {', '.join(FOCUSES)})")
    return FOCUSES[name]

# Rows re-scored exactly in the first round of each lazy greedy step.
_LAZY_START = 64


class SearchSession:
    """One bar's relevance-feedback search over a library.

    ``library``: anything with ``ids (N,) int64`` (row → segment id) and
    ``features`` having ``intensity_norm (N,)``, ``mirror_row (N,)`` (-1 for
    none) and what ``measure`` reads (``traj`` for "moves", ``eig_vecs`` and
    ``eig_vals`` for "eros") — e.g. :class:`engine.library.Library`. The session
    reads the feature arrays once, at construction; after the library changes,
    rebuild it with ``from_json``.

    ``bar_intensity_norm``: the bar's music intensity normalised to [0, 1].

    Attributes (read-only outside this class): ``k`` Search presses so far,
    ``tau``, ``rho``, ``measure``, ``focus`` (a :class:`Focus`), ``page_size``,
    ``shown`` (ids in the order shown), ``good`` and ``bad`` (ids, in the order
    marked), ``page`` (ids on screen), ``pages`` (every page so far, first page
    first), ``reasons`` (why each id of ``page`` is there, see :meth:`reason`).
    """

    def __init__(self, library, bar_intensity_norm: float, *, rho: float = 0.5, page_size: int = 6, exclude=(),
                 measure: str = DEFAULT_MEASURE, focus: str = DEFAULT_FOCUS):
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
        self.page: list[int] = []
        self.pages: list[list[int]] = []
        self.exclude: list[int] = []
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
        self._argmin_d = np.full(N, -1, dtype=np.int64)  # which shown row gave min_d
        self._available = np.ones(N, dtype=bool)
        self._pending = np.zeros(0, dtype=np.int64)  # rows of S_n not yet folded into _min_d
        if len(exclude):
            rows = self.rows_of(exclude)
            self._available[rows] = False
            self.exclude = [int(i) for i in self._ids[rows]]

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

    def weights(self) -> tuple[float, float]:
        """``(ρ, τ)`` the next page is scored with: the music weight as the focus
        sets it for the current marks, and τ."""
        rho = self.rho * (self.focus.music_with_marks if self.good else 1.0)
        return rho, self.tau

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

    def search(self, good=(), unmark=(), bad=(), unbad=()) -> list[int]:
        """One Search press: add ``good`` to ``L`` (remove ``unmark``), add ``bad``
        to ``N`` (remove ``unbad``), ``k += 1``, ``τ ← τ_k``, and return the next
        page of up to ``page_size`` ids. An id marked and unmarked at once ends
        unmarked; marking an id Good takes it out of ``N`` and vice versa."""
        if not self.pages:
            raise RuntimeError("search() before first_page()")
        marks = self._changes(good, unmark, bad, unbad)
        self.k += 1
        return self._advance(marks)

    def more_like(self, seg_id: int) -> list[int]:
        """"More like this": a Search press with ``seg_id`` as the only Good mark."""
        seg_id = int(seg_id)
        self.rows_of([seg_id])
        return self.search(good=[seg_id], unmark=[i for i in self.good if i != seg_id])

    def _changes(self, good, unmark, bad, unbad) -> dict:
        ids = {name: [int(i) for i in self._ids[self.rows_of(v)]]
               for name, v in (("good", good), ("unmark", unmark), ("bad", bad), ("unbad", unbad))}
        unmark_set = set(ids["unmark"]) | set(ids["bad"])  # Not like this takes a Good mark away
        unbad_set = set(ids["unbad"]) | set(ids["good"])
        in_l, in_n = set(self.good), set(self.bad)
        added = [i for i in dict.fromkeys(ids["good"]) if i not in in_l and i not in set(ids["unmark"])]
        added_n = [i for i in dict.fromkeys(ids["bad"]) if i not in in_n and i not in set(ids["unbad"])]
        removed = sorted(unmark_set & in_l)
        removed_n = sorted((unbad_set & in_n) - set(added_n))
        return {k: v for k, v in (("good", added), ("unmark", removed), ("bad", added_n), ("unbad", removed_n)) if v}

    def _advance(self, marks: dict) -> list[int]:
        self._fold(marks)
        if self.k:
            self.tau = self.focus.tau_decay ** self.k
            if self.good:
                self.tau = max(self.tau, self.focus.tau_floor)
        rows = self._pick_page()
        self._record(rows, marks)
        return list(self.page)

    def _update_marks(self, marks: dict) -> None:
        gone = set(marks.get("unmark", ()))
        self.good = [i for i in self.good if i not in gone] + list(marks.get("good", ()))
        gone = set(marks.get("unbad", ()))
        self.bad = [i for i in self.bad if i not in gone] + list(marks.get("bad", ()))

    def _fold(self, marks: dict) -> None:
        """Bring ``min_D``, ``max_sim_L`` and ``max_sim_N`` up to date: the previous
        page's picks and the new marks go through the library in one pass."""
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
        if not self.focus.variety_from_marks:
            # min_D runs over S_n \ L. An unmarked shown move rejoins it (a
            # minimum only falls: fold it in); a newly marked one leaves it, and
            # only the rows whose nearest shown move it was need their minimum
            # again, over what is left.
            good_rows = set(self.rows_of(self.good).tolist())
            shown_rows = set(self.rows_of(self.shown).tolist())
            back = [r for r in self.rows_of(marks.get("unmark", ())).tolist()
                    if r in shown_rows and r not in set(pending.tolist())]
            pending = np.asarray([r for r in pending.tolist() if r not in good_rows] + back, dtype=np.int64)
            left = self.rows_of(marks.get("good", ()))
            if len(left):
                self._refresh_min_without(left, good_rows)
        batch = np.concatenate([pending, self.rows_of(added), self.rows_of(added_n)])
        self._pending = np.zeros(0, dtype=np.int64)
        if len(batch) == 0:
            return
        sims = similarity_rows(self._feats, batch, self.measure)
        p, g = len(pending), len(added)
        if p:
            arg = np.argmax(sims[:, :p], axis=1)
            d = 1.0 - sims[np.arange(N), arg]
            closer = d < self._min_d
            self._min_d[closer] = d[closer]
            self._argmin_d[closer] = pending[arg[closer]]
        if g:
            block = sims[:, p:p + g]
            arg = np.argmax(block, axis=1)
            best = block[np.arange(N), arg]
            better = best > self._max_sim_l
            self._max_sim_l[better] = best[better]
            self._best_l[better] = np.asarray(added, dtype=np.int64)[arg[better]]
        if len(added_n):
            np.maximum(self._max_sim_n, sims[:, p + g:].max(axis=1), out=self._max_sim_n)

    def _refresh_min_without(self, left: np.ndarray, good_rows: set) -> None:
        """``min_D`` again for the rows whose nearest folded shown move is among
        ``left`` (moves just marked Good), over the folded shown moves not in L."""
        rows = np.flatnonzero(np.isin(self._argmin_d, left))
        if not len(rows):
            return
        pending = set(self._pending.tolist())
        keep = np.asarray([r for r in self.rows_of(self.shown).tolist() if r not in good_rows and r not in pending],
                          dtype=np.int64)
        self._min_d[rows] = 1.0
        self._argmin_d[rows] = -1
        if not len(keep):
            return
        sims = similarity_matrix(self._feats, rows, keep, self.measure)
        arg = np.argmax(sims, axis=1)
        self._min_d[rows] = 1.0 - sims[np.arange(len(rows)), arg]
        self._argmin_d[rows] = keep[arg]

    def _record(self, rows: np.ndarray, marks: dict) -> None:
        # The picks join S_n now; their rows are folded into min_D at the next
        # press, together with that press's marks (one pass instead of two).
        self._available[rows] = False
        self._pending = np.asarray(rows, dtype=np.int64)
        page = [int(i) for i in self._ids[rows]]
        self.page = page
        self.pages.append(page)
        self.shown.extend(page)
        entry = {"good": [], "unmark": [], "bad": [], "unbad": []}
        entry.update({k: list(v) for k, v in marks.items()})
        entry["page"] = page
        self._history.append(entry)

    def _pick_page(self) -> np.ndarray:
        rho_w, tau_w = self.weights()
        rho, tau = np.float32(rho_w), np.float32(tau_w)
        one = np.float32(1.0)
        coef = (one - rho) * tau
        taste = (one - rho) * (one - tau) * (self._max_sim_l - self._max_sim_n)
        base = rho * self._rel + taste
        page_min = self._min_d.copy()
        bound = base + coef * page_min  # an upper bound of each row's score from here on
        avail = self._available.copy()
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
        if len(rows) > len(bound) // 4:  # many rows: one pass beats gathering them
            sims = similarity_rows(self._feats, picks, self.measure)[rows]
        else:
            sims = similarity_matrix(self._feats, rows, picks, self.measure)
        exact_min = np.minimum(page_min[rows], 1.0 - sims.max(axis=1))
        page_min[rows] = exact_min
        bound[rows] = base[rows] + coef * exact_min
        fresh[rows] = len(picks)

    # -------------------------------------------------------------- JSON state
    def to_json(self) -> dict:
        """The whole state as plain JSON (ints, floats, lists).

        The running vectors are also remembered in a small in-memory cache, so
        that ``from_json`` of this very state (the editor does that on every
        Search and undo) need not replay the history through the library."""
        d = {
            "format": FORMAT,
            "schema_version": SCHEMA_VERSION,
            "bar_intensity_norm": self.bar_intensity_norm,
            "rho": self.rho,
            "measure": self.measure,
            "focus": self.focus.name,
            "page_size": self.page_size,
            "k": self.k,
            "tau": self.tau,
            "shown": list(self.shown),
            "good": list(self.good),
            "bad": list(self.bad),
            "page": list(self.page),
            "pages": [list(p) for p in self.pages],
            "exclude": list(self.exclude),
            "history": [{k: list(h[k]) for k in ("good", "unmark", "bad", "unbad", "page")} for h in self._history],
        }
        _STATE_CACHE.put(self._feats, d, self._vectors())
        return d

    def _vectors(self):
        return (self._min_d, self._max_sim_l, self._max_sim_n, self._best_l, self._argmin_d, self._pending)

    @classmethod
    def from_json(cls, d: dict, library, *, use_cache: bool = True) -> "SearchSession":
        """Rebuild a session saved by :meth:`to_json` on ``library``. The running
        vectors are replayed from the history, so the next page is the same as
        the saved session's (``use_cache=False`` always replays). A schema-1
        state (before measures, focus and bad marks) is read as the paper's
        Eros and focus, which is what made it. ``InputError`` if the data is
        not a session or names segments the library does not have."""
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise InputError(None, "search session: not a furitsuke search session")
        version = d.get("schema_version")
        if not isinstance(version, int) or isinstance(version, bool) or version > SCHEMA_VERSION:
            raise InputError(None, f"search session: schema version {version!r} is newer than this program "
                                   f"understands ({SCHEMA_VERSION})")
        if version < 2:
            d = dict(d, measure="eros", focus="paper", bad=[])
        try:
            s = cls(library, d["bar_intensity_norm"], rho=d["rho"], page_size=d["page_size"],
                    exclude=d.get("exclude", []), measure=d["measure"], focus=d["focus"])
            cached = _STATE_CACHE.get(s._feats, d) if use_cache else None
            for h in d["history"]:
                marks = {k: [int(i) for i in h.get(k, [])] for k in ("good", "unmark", "bad", "unbad")}
                marks = {k: v for k, v in marks.items() if v}
                page = [int(i) for i in h["page"]]
                if cached is None:
                    s._fold(marks)
                else:
                    s._update_marks(marks)
                s._record(s.rows_of(page), marks)
            if cached is not None:
                s._min_d, s._max_sim_l, s._max_sim_n, s._best_l, s._argmin_d, s._pending = cached
            s.k = int(d["k"])
            s.tau = float(d["tau"])
            s._recompute_reasons()
        except KeyError as err:
            raise InputError(None, f"search session: missing or unknown entry {err}") from None
        except (TypeError, ValueError) as err:
            raise InputError(None, f"search session: {err}") from None
        try:
            consistent = (s.shown == [int(i) for i in d.get("shown", s.shown)]
                          and s.good == [int(i) for i in d.get("good", s.good)]
                          and s.bad == [int(i) for i in d.get("bad", s.bad)]
                          and s.pages == [[int(i) for i in p] for p in d.get("pages", s.pages)])
        except (TypeError, ValueError):
            consistent = False
        if not consistent:
            raise InputError(None, "search session: shown/good/pages disagree with its history")
        return s

    def _recompute_reasons(self) -> None:
        """The current page's reasons after a restore: the last page's picks are
        still pending, so ``min_D`` is what the page was chosen against, short
        of the page's own earlier picks, which are added here."""
        self.reasons = {}
        if not self.page:
            return
        rows = self.rows_of(self.page)
        sims = similarity_matrix(self._feats, rows, rows, self.measure)
        for n, r in enumerate(rows):
            page_min = float(self._min_d[r])
            if n:
                page_min = min(page_min, float(1.0 - sims[n, :n].max()))
            self.reasons[int(self._ids[r])] = self._reason_for(r, page_min)


class _StateCache:
    """The last few sessions' running vectors, keyed by the library's feature
    arrays and the session's JSON state. Values are private copies, handed out
    as copies, so a hit restores exactly the vectors a replay would rebuild."""

    def __init__(self, size: int = 16):
        self.size = size
        self._entries: OrderedDict = OrderedDict()
        self._lock = threading.Lock()  # the editor searches on a worker thread

    @staticmethod
    def _key(feats, d: dict):
        try:
            state = json.dumps({k: d.get(k) for k in ("bar_intensity_norm", "rho", "measure", "focus", "page_size",
                                                      "exclude", "history")},
                               sort_keys=True)
        except (TypeError, ValueError):
            return None
        return id(feats.eig_vecs), len(feats.eig_vecs), state

    def put(self, feats, d: dict, arrays) -> None:
        key = self._key(feats, d)
        if key is None:
            return
        value = (weakref.ref(feats.eig_vecs), tuple(a.copy() for a in arrays))
        with self._lock:
            self._entries[key] = value
            self._entries.move_to_end(key)
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)

    def get(self, feats, d: dict):
        key = self._key(feats, d)
        if key is None:
            return None
        with self._lock:
            entry = self._entries.get(key)
            if entry is None or entry[0]() is not feats.eig_vecs:
                return None
            self._entries.move_to_end(key)
        return tuple(a.copy() for a in entry[1])

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()


_STATE_CACHE = _StateCache()


