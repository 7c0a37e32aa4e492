"""``experiment style``: does a creator who wants a *kind* of movement get to see it? (issue 25 item 6)

A simulated creator wants moves of one *category*, named by the takes' file
names: all takes whose path matches a pattern (a folder, a dancer's prefix),
or one routine (the takes danced together, :func:`engine.search.filters.routines`).
Their judgement is that label, not the search's ``Sim``. On every page they
mark Good the category's candidates (the first ``MAX_MARKS`` of them in page
order) and press Search; on a page with none they press Search with nothing
marked (arm ``search``) or Something different (arm ``different``). Arm
``random``: six unseen segments drawn at random a page. The bar's loudness is
drawn uniformly, independently of the category.

Reported per category and arm:

- ``seen_at_5``: the share of sessions where a candidate of the category is on
  one of pages 0–5 (page 0 is the first page, before any press);
- ``precision_after_seen``: over the sessions that saw one, the mean share of
  the category among the ``AFTER`` pages that follow the first page showing
  it (a fixed window, so every such session counts alike);
- ``precision_cap``: the most ``precision_after_seen`` could be, given what was
  shown up to the first hit: a move is never shown twice for a bar and its
  mirror twin counts as shown, so a category with fewer moves left than the
  ``AFTER`` pages' places cannot fill them (routine 05 of the shared library:
  15 moves, at most 0.78, 0.75 on average over its creators);
- and the category's share of the library, beside them;
- ``neighbours_in_category``: how far ``Sim`` itself tells the category
  apart, the mean share of each of its moves' ``NEIGHBOURS`` nearest moves
  (under the search's measure) that are in the category too. A search steered
  by ``Sim`` cannot keep a category on the pages much better than its moves'
  neighbourhoods do: the salsa routines of the shared library (couples dancing
  the same steps) score about 0.2, the salsa folder 1.0.

The default categories (:func:`default_categories`) are every routine and
every folder of takes, each kept once (a folder that is one routine is one
category), of at least ``MIN_SHARE`` of the library and less than all of it.
``bench/bench_variety.py`` runs the same creator (:func:`creator_pages`) on its
two-style libraries.
"""
from __future__ import annotations

import fnmatch
import posixpath
from dataclasses import dataclass

import numpy as np

from engine.progress import NULL
from engine.search.filters import routines
from engine.search.session import DEFAULT_FOCUS, SearchSession
from engine.search.similarity import DEFAULT_MEASURE, similarity_matrix

MAX_MARKS = 3
SEEN_PAGES = 6  # seen@5: pages 0..5
AFTER = 3  # pages after the first hit that precision reads
MIN_SHARE = 0.05
NEIGHBOURS = 10
ARMS = ("search", "different", "random")


@dataclass(frozen=True)
class Category:
    """A category the creator wants: ``name``, how it was named (``kind``:
    "routine", "folder" or "pattern") and its library rows ``(N,) bool``."""

    name: str
    kind: str
    rows: np.ndarray

    @property
    def share(self) -> float:
        return float(self.rows.mean()) if len(self.rows) else 0.0


def _path(p: str) -> str:
    return str(p).replace("\\", "/")


def _stem(p: str) -> str:
    return posixpath.splitext(posixpath.basename(_path(p)))[0]


def pattern_category(library, pattern: str) -> Category:
    """The takes whose path or file name matches ``pattern`` (``fnmatch``, ``*``
    crosses folders: ``*salsa*``, ``*/60_0?_*``, ``dancer?.bvh``)."""
    segs = library.segments
    paths = {t.id: _path(t.path) for t in library.takes}
    hit = {tid for tid, p in paths.items()
           if fnmatch.fnmatchcase(p, pattern) or fnmatch.fnmatchcase(posixpath.basename(p), pattern)}
    return Category(pattern, "pattern", np.array([s.take_id in hit for s in segs], dtype=bool))


def default_categories(library, min_share: float = MIN_SHARE) -> list[Category]:
    """Every routine and every folder of takes (by the takes' own paths),
    kept once each, with at least ``min_share`` of the library and not all of it."""
    segs = library.segments
    take_of = np.array([s.take_id for s in segs], dtype=np.int64)
    paths = {t.id: _path(t.path) for t in library.takes}
    out: list[Category] = []
    for group in routines(library):
        stems = [_stem(paths[t]) for t in group]
        out.append(Category("+".join(stems), "routine", np.isin(take_of, group)))
    folders: dict[str, list[int]] = {}
    for tid, p in paths.items():
        folders.setdefault(posixpath.dirname(p), []).append(tid)
    for folder, tids in sorted(folders.items()):
        out.append(Category(posixpath.basename(folder) + "/", "folder", np.isin(take_of, tids)))
    kept, seen = [], set()
    for c in out:
        key = c.rows.tobytes()
        if key in seen or not min_share <= c.share < 1.0:
            continue
        seen.add(key)
        kept.append(c)
    return kept


def creator_pages(library, wanted, bar: float, arm: str, pages: int, *, focus: str = DEFAULT_FOCUS,
                  measure: str = DEFAULT_MEASURE, rho: float = 0.5, page_size: int = 6, rng=None) -> list[list[int]]:
    """The rows of pages 0..pages−1 that one simulated creator sees (``wanted (N,) bool``:
    the category's rows): marks Good the wanted candidates (at most ``MAX_MARKS``)
    and presses Search; with none on the page, Search with nothing marked
    (``arm="search"``) or Something different (``"different"``). ``"random"``:
    unseen segments drawn at random (``rng``)."""
    ids = np.asarray(library.ids)
    if arm == "random":
        order = (rng or np.random.default_rng()).permutation(len(ids))
        return [order[k * page_size:(k + 1) * page_size].tolist() for k in range(pages)]
    s = SearchSession(library, bar, rho=rho, page_size=page_size, measure=measure, focus=focus)
    page = s.first_page()
    out = []
    for k in range(pages):
        rows = s.rows_of(page).tolist()
        out.append(rows)
        if k == pages - 1:
            break
        good = [int(ids[r]) for r in rows if wanted[r]][:MAX_MARKS]
        page = s.search(good=good) if good or arm == "search" else s.something_different()
    return out


def score_pages(wanted, sessions_pages, seen_pages: int = SEEN_PAGES, after: int = AFTER, twin=None) -> dict:
    """``{"seen_at_5", "precision_after_seen", "precision_cap"}`` of some sessions' pages
    (rows); ``twin (N,)``: each row's mirror twin or -1 (None: no twins)."""
    move = np.arange(len(wanted)) if twin is None else np.where(np.asarray(twin) >= 0, np.minimum(
        np.arange(len(wanted)), np.asarray(twin)), np.arange(len(wanted)))  # one id per move and its twin
    seen, prec, cap = [], [], []
    for got in sessions_pages:
        hit = [k for k, rows in enumerate(got[:seen_pages]) if wanted[rows].any()]
        seen.append(bool(hit))
        later = [r for rows in got[hit[0] + 1:hit[0] + 1 + after] for r in rows] if hit else []
        if later:
            prec.append(float(wanted[later].mean()))
            shown = set(move[[r for rows in got[:hit[0] + 1] for r in rows]].tolist())
            left = len(set(move[wanted].tolist()) - shown)
            cap.append(min(left, len(later)) / len(later))
    return {"seen_at_5": round(float(np.mean(seen)), 4),
            "precision_after_seen": round(float(np.mean(prec)), 4) if prec else None,
            "precision_cap": round(float(np.mean(cap)), 4) if cap else None}


def neighbours_in_category(library, categories, measure: str = DEFAULT_MEASURE, k: int = NEIGHBOURS) -> list:
    """Per category, the mean share of its moves' ``k`` nearest moves under ``Sim``
    that are in it too (O(N²): for libraries of a few thousand moves)."""
    N = len(library.ids)
    rows = np.arange(N)
    sim = similarity_matrix(library.features, rows, rows, measure)
    np.fill_diagonal(sim, -np.inf)
    k = min(k, N - 1)
    near = np.argpartition(-sim, k - 1, axis=1)[:, :k] if k > 0 else np.zeros((N, 0), np.int64)
    return [round(float(c.rows[near[c.rows]].mean()), 4) if c.rows.any() and k > 0 else None for c in categories]


def run_style(library, categories=None, *, sessions: int = 100, seed: int = 0, focus: str = DEFAULT_FOCUS,
              measure: str = DEFAULT_MEASURE, rho: float = 0.5, page_size: int = 6, arms=ARMS,
              progress=NULL) -> dict:
    """Every arm on every category (default: :func:`default_categories`), ``sessions``
    creators each (the same bars for every arm and category).

    Returns ``{"categories": [{"name", "kind", "share", "segments", "neighbours_in_category", "arms": {arm:
    {"seen_at_5", "precision_after_seen"}}}], "summary": {arm: {"seen_at_5_min",
    "precision_after_seen_min"}}, "settings": {...}}``."""
    N = len(library.ids)
    if N < page_size + 1:
        raise ValueError(f"the library needs more than {page_size} segments, it has {N}")
    cats = default_categories(library) if categories is None else list(categories)
    bars = np.random.default_rng(seed).random(sessions)
    pages = SEEN_PAGES + AFTER
    table = []
    purity = neighbours_in_category(library, cats, measure)
    for c_i, cat in enumerate(cats):
        row = {"name": cat.name, "kind": cat.kind, "share": round(cat.share, 4), "segments": int(cat.rows.sum()),
               "neighbours_in_category": purity[c_i], "arms": {}}
        for arm in arms:
            got = [creator_pages(library, cat.rows, float(bar), arm, pages, focus=focus, measure=measure, rho=rho,
                                 page_size=page_size, rng=np.random.default_rng([seed, n]))
                   for n, bar in enumerate(bars)]
            row["arms"][arm] = score_pages(cat.rows, got, twin=getattr(library.features, "mirror_row", None))
        table.append(row)
        progress.update((c_i + 1) / max(len(cats), 1), f"category {c_i + 1}/{len(cats)}")
    summary = {}
    for arm in arms:
        seen = [r["arms"][arm]["seen_at_5"] for r in table]
        prec = [r["arms"][arm]["precision_after_seen"] for r in table if r["arms"][arm]["precision_after_seen"]
                is not None]
        summary[arm] = {"seen_at_5_min": min(seen) if seen else None,
                        "precision_after_seen_min": min(prec) if prec else None}
    return {
        "experiment": "style",
        "categories": table,
        "summary": summary,
        "settings": {"sessions": sessions, "seed": seed, "focus": focus, "measure": measure, "rho": rho,
                     "page_size": page_size, "library_segments": int(N), "max_marks": MAX_MARKS,
                     "seen": f"a candidate of the category on pages 0-{SEEN_PAGES - 1}",
                     "precision": f"the category's share of the {AFTER} pages after the first one showing it",
                     "loudness": "uniform, independent of the category"},
    }
