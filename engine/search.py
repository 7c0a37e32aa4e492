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

from .messages import msg
from .errors import InputError
from .similarity import mean_pairwise_dissimilarity, similarity_matrix, similarity_rows

TAU_DECAY = 19.0 / 20.0
FORMAT = "furitsuke-search-session"
SCHEMA_VERSION = 1

# Rows re-scored exactly in the first round of each lazy greedy step.
_LAZY_START = 64


class SearchSession:
    """One bar's relevance-feedback search over a library.

    ``library``: anything with ``ids (N,) int64`` (row → segment id) and
    ``features`` having ``intensity_norm (N,)``, ``eig_vecs (N, K, D)``,
    ``eig_vals (N, K)`` and ``mirror_row (N,)`` (-1 for none) — e.g.
    :class:`engine.library.Library`. The session reads the feature arrays once,
    at construction; after the library changes, rebuild it with ``from_json``.

    ``bar_intensity_norm``: the bar's music intensity normalised to [0, 1].

    Attributes (read-only outside this class): ``k`` Search presses so far,
    ``tau``, ``rho``, ``page_size``, ``shown`` (ids in the order shown),
    ``good`` (ids, in the order marked), ``page`` (ids on screen), ``pages``
    (every page so far, first page first).
    """

    def __init__(self, library, bar_intensity_norm: float, *, rho: float = 0.5, page_size: int = 6, exclude=()):
        bar = float(bar_intensity_norm)
        if not math.isfinite(bar):
            raise ValueError(f"bar intensity must be a finite number, got {bar_intensity_norm!r}")
        if not 0.0 <= float(rho) <= 1.0:
            raise ValueError(f"rho must be in [0, 1], got {rho!r}")
        if int(page_size) < 1:
            raise ValueError(f"page_size must be at least 1, got {page_size!r}")
        self.library = library
        self.bar_intensity_norm = bar
        self.rho = float(rho)
        self.page_size = int(page_size)
        self.k = 0
        self.tau = 1.0
        self.shown: list[int] = []
        self.good: list[int] = []
        self.page: list[int] = []
        self.pages: list[list[int]] = []
        self.exclude: list[int] = []
        # One entry per page: the marks given with the press that made it, and the page.
        self._history: list[dict] = []

        feats = library.features
        self._feats = feats
        self._ids = np.asarray(library.ids, dtype=np.int64).reshape(-1)
        N = len(self._ids)
        if feats.eig_vecs.shape[0] != N or len(feats.intensity_norm) != N:
            raise ValueError("library features are not aligned with library.ids")
        self._sorter = np.argsort(self._ids, kind="stable")
        self._sorted_ids = self._ids[self._sorter]
        mirror = getattr(feats, "mirror_row", None)
        self._mirror_row = np.full(N, -1, np.int64) if mirror is None else np.asarray(mirror, np.int64)
        intensity = np.asarray(feats.intensity_norm, dtype=np.float32)
        self._rel = (1.0 - np.abs(np.float32(bar) - intensity)).astype(np.float32)
        self._min_d = np.ones(N, dtype=np.float32)
        self._max_sim_l = np.zeros(N, dtype=np.float32)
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

    # ------------------------------------------------------------------ search
    def first_page(self) -> list[int]:
        """The first page (``k = 0``, ``τ = 1``). Computed once; later calls return it."""
        if self.pages:
            return list(self.pages[0])
        return self._advance([], [])

    def search(self, good=(), unmark=()) -> list[int]:
        """One Search press: add ``good`` to ``L`` (remove ``unmark``), ``k += 1``,
        ``τ ← 19/20 τ``, and return the next page of up to ``page_size`` ids."""
        if not self.pages:
            raise RuntimeError("search() before first_page()")
        good_rows = self.rows_of(good)
        unmark_rows = self.rows_of(unmark)
        in_l = set(self.good)
        added = []
        for i in self._ids[good_rows]:
            if int(i) not in in_l:
                added.append(int(i))
                in_l.add(int(i))
        removed = sorted({int(i) for i in self._ids[unmark_rows]} & in_l)
        added = [i for i in added if i not in removed]  # marked and unmarked at once: unmarked
        self.k += 1
        self.tau *= TAU_DECAY
        return self._advance(added, removed)

    def _advance(self, added: list[int], removed: list[int]) -> list[int]:
        self._fold(added, removed)
        rows = self._pick_page()
        self._record(rows, added, removed)
        return list(self.page)

    def _update_good(self, added: list[int], removed: list[int]) -> None:
        if removed:
            gone = set(removed)
            self.good = [i for i in self.good if i not in gone]
        self.good.extend(added)

    def _fold(self, added: list[int], removed: list[int]) -> None:
        """Bring ``min_D`` and ``max_sim_L`` up to date: the previous page's picks
        and the new good marks go through the library in one pass."""
        self._update_good(added, removed)
        if removed:
            # A maximum cannot be un-folded: recompute it over what is left of L.
            self._max_sim_l = np.zeros(len(self._ids), dtype=np.float32)
            if self.good:
                self._max_sim_l = similarity_rows(self._feats, self.rows_of(self.good)).max(axis=1)
            added = []
        pending = self._pending
        batch = np.concatenate([pending, self.rows_of(added)])
        if len(batch) == 0:
            return
        sims = similarity_rows(self._feats, batch)
        if len(pending):
            np.minimum(self._min_d, 1.0 - sims[:, :len(pending)].max(axis=1), out=self._min_d)
        if len(added):
            np.maximum(self._max_sim_l, sims[:, len(pending):].max(axis=1), out=self._max_sim_l)
        self._pending = np.zeros(0, dtype=np.int64)

    def _record(self, rows: np.ndarray, added: list[int], removed: list[int]) -> None:
        # The picks join S_n now; their rows are folded into min_D at the next
        # press, together with that press's marks (one pass instead of two).
        self._available[rows] = False
        self._pending = np.asarray(rows, dtype=np.int64)
        page = [int(i) for i in self._ids[rows]]
        self.page = page
        self.pages.append(page)
        self.shown.extend(page)
        self._history.append({"good": list(added), "unmark": list(removed), "page": page})

    def _pick_page(self) -> np.ndarray:
        rho, tau = np.float32(self.rho), np.float32(self.tau)
        coef = (np.float32(1.0) - rho) * tau
        base = rho * self._rel + (np.float32(1.0) - rho) * (np.float32(1.0) - tau) * self._max_sim_l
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
        return np.asarray(picks, dtype=np.int64)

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
            sims = similarity_rows(self._feats, picks)[rows]
        else:
            sims = similarity_matrix(self._feats, rows, picks)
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
            "page_size": self.page_size,
            "k": self.k,
            "tau": self.tau,
            "shown": list(self.shown),
            "good": list(self.good),
            "page": list(self.page),
            "pages": [list(p) for p in self.pages],
            "exclude": list(self.exclude),
            "history": [{"good": list(h["good"]), "unmark": list(h["unmark"]), "page": list(h["page"])}
                        for h in self._history],
        }
        _STATE_CACHE.put(self._feats, d, (self._min_d, self._max_sim_l, self._pending))
        return d

    @classmethod
    def from_json(cls, d: dict, library) -> "SearchSession":
        """Rebuild a session saved by :meth:`to_json` on ``library``. The running
        vectors are replayed from the history, so the next page is the same as
        the saved session's. ``InputError`` if the data is not a session or
        names segments the library does not have."""
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise InputError(None, msg("session.not_session", "search session: not a furitsuke search session"))
        version = d.get("schema_version")
        if not isinstance(version, int) or version > SCHEMA_VERSION:
            raise InputError(None, msg("session.newer", "search session: schema version {version} is newer than "
                                       "this program understands ({ours})", version=repr(version),
                                       ours=SCHEMA_VERSION))
        try:
            s = cls(library, d["bar_intensity_norm"], rho=d["rho"], page_size=d["page_size"],
                    exclude=d.get("exclude", []))
            cached = _STATE_CACHE.get(s._feats, d)
            for h in d["history"]:
                added, removed, page = [int(i) for i in h["good"]], [int(i) for i in h["unmark"]], [
                    int(i) for i in h["page"]]
                if cached is None:
                    s._fold(added, removed)
                else:
                    s._update_good(added, removed)
                s._record(s.rows_of(page), added, removed)
            if cached is not None:
                s._min_d, s._max_sim_l, s._pending = cached
            s.k = int(d["k"])
            s.tau = float(d["tau"])
        except KeyError as err:
            raise InputError(None, msg("session.missing", "search session: missing or unknown entry {entry}",
                                       entry=err)) from None
        except (TypeError, ValueError) as err:
            raise InputError(None, msg("session.bad", "search session: {reason}", reason=err)) from None
        try:
            consistent = (s.shown == [int(i) for i in d.get("shown", s.shown)]
                          and s.good == [int(i) for i in d.get("good", s.good)]
                          and s.pages == [[int(i) for i in p] for p in d.get("pages", s.pages)])
        except (TypeError, ValueError):
            consistent = False
        if not consistent:
            raise InputError(None, msg("session.inconsistent", "search session: shown/good/pages disagree with "
                                   "its history"))
        return s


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
            state = json.dumps({k: d.get(k) for k in ("bar_intensity_norm", "rho", "page_size", "exclude", "history")},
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


# ------------------------------------------------------------------ figure 4
def simulate_figure4(library, bar_intensities, *, sessions: int = 50, searches: int = 10, seed: int = 0,
                     rho: float = 0.5, page_size: int = 6, control: bool = True, progress=None) -> dict:
    """The paper's §4.1 experiment with simulated creators (SPEC §4, figure 4).

    Each session picks a random bar (its normalised intensity from
    ``bar_intensities``) and a hidden random target segment. The target is
    excluded from the candidates (a creator has a move *in mind*, not
    necessarily one the library holds exactly; otherwise the target itself
    would soon be shown and marked). On every page the simulated creator marks
    good the candidate with the highest ``Sim`` to the target, then presses
    Search. Returns, per search count ``k = 0..searches``, eq. 9 (the mean
    pairwise ``D`` of the page's candidates) averaged over the sessions whose
    page had at least two candidates, and the mean ``Sim`` of the page to the
    target (how close the search came).

    For scale, ``random_page_dissimilarity`` is eq. 9 of random pages from the
    whole library; with ``control`` every session is also run for the same bar
    and target with a creator who marks nothing
    (``mean_dissimilarity_no_feedback``): what the exclusion of shown segments
    and the τ decay do on their own, without relevance feedback.
    """
    bar_intensities = np.asarray(bar_intensities, dtype=np.float64).reshape(-1)
    if len(bar_intensities) == 0:
        raise ValueError("the song has no bars")
    ids = np.asarray(library.ids, dtype=np.int64)
    if len(ids) < 2:
        raise ValueError("the library needs at least 2 segments")
    feats = library.features
    rng = np.random.default_rng(seed)
    K = searches + 1
    div, near = np.zeros(K), np.zeros(K)
    count, count_near = np.zeros(K, dtype=np.int64), np.zeros(K, dtype=np.int64)
    div_control, count_control = np.zeros(K), np.zeros(K, dtype=np.int64)

    def run(bar, target_row, feedback):
        s = SearchSession(library, bar_intensities[bar], rho=rho, page_size=page_size, exclude=[int(ids[target_row])])
        page, best = s.first_page(), None
        for k in range(K):
            if k > 0:
                page = s.search(good=[best] if feedback and best is not None else [])
            rows = s.rows_of(page)
            sim_t = similarity_matrix(feats, rows, [target_row])[:, 0] if len(rows) else None
            best = page[int(np.argmax(sim_t))] if len(rows) else None
            yield k, rows, sim_t

    for n in range(sessions):
        bar = int(rng.integers(len(bar_intensities)))
        target_row = int(rng.integers(len(ids)))
        for k, rows, sim_t in run(bar, target_row, feedback=True):
            if sim_t is not None:
                near[k] += float(sim_t.mean())
                count_near[k] += 1
            if len(rows) >= 2:
                div[k] += mean_pairwise_dissimilarity(feats, rows)
                count[k] += 1
        if control:
            for k, rows, _ in run(bar, target_row, feedback=False):
                if len(rows) >= 2:
                    div_control[k] += mean_pairwise_dissimilarity(feats, rows)
                    count_control[k] += 1
        if progress is not None:
            progress.update((n + 1) / sessions, f"session {n + 1}/{sessions}")
    n_page = min(page_size, len(ids))
    random_div = float(np.mean([mean_pairwise_dissimilarity(feats, rng.choice(len(ids), n_page, replace=False))
                                for _ in range(200)])) if n_page >= 2 else float("nan")
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_div = div / count
        mean_near = near / count_near
        mean_control = div_control / count_control
    entries = []
    for k in range(K):
        e = {"k": k, "mean_dissimilarity": _num(mean_div[k]), "mean_target_similarity": _num(mean_near[k]),
             "sessions": int(count[k])}
        if control:
            e["mean_dissimilarity_no_feedback"] = _num(mean_control[k])
        entries.append(e)
    return {
        "experiment": "figure4",
        "searches": entries,
        "random_page_dissimilarity": _num(random_div),
        "settings": {"sessions": sessions, "searches": searches, "seed": seed, "rho": rho,
                     "page_size": page_size, "library_segments": int(len(ids)), "bars": int(len(bar_intensities)),
                     "tau_decay": TAU_DECAY, "target": "random segment, excluded from candidates",
                     "user": "marks good the candidate with the highest Sim to the target",
                     "control": "same bars and targets, nothing marked" if control else None},
    }


def _num(x: float):
    return None if not np.isfinite(x) else round(float(x), 6)
