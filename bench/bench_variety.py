"""Does a creator who wants a minority style ever get to see it? (issue 25 items 2 and 3)

    FURITSUKE_DATA=../shared/data python bench/bench_variety.py [--sessions 200] [--pages 6]
        [--library salsa+bandai|all|generated] [--db PATH]
    python bench/bench_variety.py --press-sizes 100000 [--repeats 5]
    python bench/bench_variety.py --unmarked LIB.sqlite [--sessions 60] [--arm search|different]

A simulated creator wants moves of one *style* (the minority of a two-style
library; the creator is ``experiment style``'s, ``engine.experiments.style``). Their judgement is the style label, which take folder a segment
comes from, not the search's ``Sim``. On every page they mark Good the
minority candidates (at most 3) and press Search; on a page with none they
press Search with nothing marked (arm ``search``), or Something different
(arm ``different``, when the session has it). Arm ``random``: six unseen
segments drawn at random a page. The bar's loudness is uniform, independent
of the style. Reported per arm: *seen@P*, the share of sessions where a
minority move is on one of pages 0..P−1; *precision after seen*, the
minority's share of the pages after the first one that shows it; and how many
of page 1's six are among page 0's nearest (the first two pages "sharing" a
region: a page-1 move whose nearest shown move under ``Sim`` is nearer than
the median nearest-neighbour distance of the library).

``--press-sizes N ...`` instead times the unmarked presses on the synthetic
libraries of ``bench/bench_search.py`` (takes of 40 segments): page 1 and page
5 of Search with nothing marked, and Something different, each prepared as
the editor does (``prepare_search`` while the page is on screen), in ms and in
feature passes (press / one plain pass over ``traj`` in the same process; the
median of ``--repeats`` bars).

``--unmarked LIB`` instead runs creators who never mark (each bar drawn
uniformly) on a library file: per category of ``experiment style``
(``default_categories``), the share of creators with one of its moves on page
0 and on pages 0–5, the takes shown on pages 0–5, the share of the library
within the median nearest-move distance of a shown move, and the mean distance
to the nearest shown move (``--arm different``: Something different).

Libraries: ``salsa+bandai`` (the shared salsa takes and the Bandai routine:
the routine is the minority), ``all`` (every shared take; minority: every
take that is not salsa), ``generated`` (synthetic "moves" features: two
clusters of moves, the minority 25% and quieter than most of the majority).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from engine.experiments.style import creator_pages  # noqa: E402
from engine.search.session import DEFAULT_FOCUS, SearchSession  # noqa: E402
from engine.search.similarity import similarity_matrix  # noqa: E402

PAGE = 6


def real_library(db: Path, which: str):
    """A Library of the shared takes and the minority flag of each row."""
    from engine.library.store import Library

    root = Path(os.environ.get("FURITSUKE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data")) / "motions"
    paths = sorted(root.rglob("*.bvh"))
    if which == "salsa+bandai":
        paths = [p for p in paths if p.parent.name in ("cmu_salsa_daz_scaled", "bandai_namco")]
    lib = Library.open(db)
    if not len(lib.ids):
        lib.import_paths(paths)
    minority = np.array(["cmu_salsa_daz_scaled" not in s.source_path for s in lib.segments])
    return lib, minority


def generated_library(seed: int = 0, n: int = 400, share: float = 0.25, dim: int = 48):
    """Two styles of "moves" features: a majority spread over 12 moves, a minority
    over 4 moves elsewhere, the minority mostly quiet (loudness rank-normalised)."""
    rng = np.random.default_rng(seed)
    m = int(round(n * share))
    major = rng.normal(size=(12, dim))
    minor = rng.normal(size=(4, dim)) + 1.5 * rng.normal(size=dim)
    traj = np.concatenate([major[rng.integers(12, size=n - m)] + 0.5 * rng.normal(size=(n - m, dim)),
                           minor[rng.integers(4, size=m)] + 0.5 * rng.normal(size=(m, dim))]).astype(np.float32)
    traj /= np.linalg.norm(traj, axis=1, keepdims=True)
    loud = np.concatenate([rng.random(n - m) * 0.6 + 0.4, rng.random(m) * 0.5])
    intensity = (np.argsort(np.argsort(loud)) / (n - 1)).astype(np.float64)
    feats = SimpleNamespace(traj=traj, intensity_norm=intensity, mirror_row=np.full(n, -1, np.int64),
                            eig_vecs=np.zeros((n, 1, 1), np.float32), eig_vals=np.zeros((n, 1), np.float32))
    minority = np.arange(n) >= n - m
    return SimpleNamespace(ids=np.arange(1, n + 1, dtype=np.int64), features=feats), minority


def run_session(lib, minority, bar, arm, pages, focus, rng):
    """The rows of pages 0..pages−1 one simulated creator sees (``experiment style``'s creator)."""
    return creator_pages(lib, minority, bar, arm, pages, focus=focus, measure="moves", page_size=PAGE, rng=rng)


def unmarked_pages(lib, bar, arm, focus):
    """Pages 0 and 1 with nothing marked: the first page, then Search (or Something different)."""
    s = SearchSession(lib, bar, page_size=PAGE, measure="moves", focus=focus)
    first = s.first_page()
    second = s.search() if arm == "search" else s.something_different()
    return [s.rows_of(first).tolist(), s.rows_of(second).tolist()]


def run(lib, minority, sessions, pages, focus, seed=0, arms=("search", "different", "random")):
    rng = np.random.default_rng(seed)
    bars = rng.random(sessions)
    sim = similarity_matrix(lib.features, np.arange(len(lib.ids)), np.arange(len(lib.ids)), "moves")
    np.fill_diagonal(sim, -np.inf)
    near = float(np.median(1.0 - sim.max(axis=1)))  # the library's median nearest-neighbour distance
    table = {}
    for arm in arms:
        if arm == "different" and not hasattr(SearchSession, "something_different"):
            continue
        seen, prec, shared = [], [], []
        for n, bar in enumerate(bars):
            got = run_session(lib, minority, float(bar), arm, pages, focus, np.random.default_rng([seed, n]))
            hit = [k for k, rows in enumerate(got) if minority[rows].any()]
            seen.append(bool(hit))
            after = [r for rows in got[hit[0] + 1:] for r in rows] if hit else []
            if after:
                prec.append(float(minority[after].mean()))
            two = got if arm == "random" else unmarked_pages(lib, float(bar), arm, focus)
            if two[0] and two[1]:
                d = 1.0 - sim[np.ix_(two[1], two[0])].max(axis=1)
                shared.append(int((d < near).sum()))
        table[arm] = {"seen": round(float(np.mean(seen)), 3),
                      "precision_after_seen": round(float(np.mean(prec)), 3) if prec else None,
                      "page1_near_page0": round(float(np.mean(shared)), 2) if shared else None}
    return table


def _ms(fn) -> float:
    t = time.perf_counter()
    fn()
    return (time.perf_counter() - t) * 1e3


def press_cost(n: int, repeats: int, focus: str = DEFAULT_FOCUS) -> dict:
    """Median ms of one plain pass and of each unmarked press at ``n`` segments."""
    from bench_search import synthetic_library

    lib = synthetic_library(n)
    arr = lib.features.traj
    ones = np.ones(arr.shape[1], dtype=np.float32)
    rows = {"plain": [], "search, page 1": [], "search, page 5": [], "something different, page 1": []}
    rng = np.random.default_rng(1)
    for _ in range(repeats):
        s = SearchSession(lib, float(rng.random()), measure="moves", focus=focus)
        s.first_page()
        d = s.copy()
        for k in range(1, 6):
            s.prepare_search()
            rows["plain"].append(_ms(lambda: arr @ ones))
            t = _ms(s.search)
            if k in (1, 5):
                rows[f"search, page {k}"].append(t)
        d.prepare_search()
        rows["something different, page 1"].append(_ms(d.something_different))
    return {"n": n, **{k: float(np.median(v)) for k, v in rows.items()}}


def unmarked(lib, sessions: int, arm: str, seed: int = 0, focus: str = DEFAULT_FOCUS) -> dict:
    """Pages 0–5 of creators who never mark (``--unmarked``)."""
    from engine.experiments.style import default_categories

    cats = default_categories(lib)
    n = len(lib.ids)
    d = 1.0 - similarity_matrix(lib.features, np.arange(n), np.arange(n), "moves").astype(np.float64)
    radius = float(np.median((d + 2.0 * np.eye(n)).min(axis=1)))
    take = np.asarray(lib.features.take)
    first, seen, takes, covered, nearest = [], [], [], [], []
    for bar in np.random.default_rng(seed).random(sessions):
        s = SearchSession(lib, float(bar), page_size=PAGE, measure="moves", focus=focus)
        s.first_page()
        for _ in range(5):
            s.search() if arm == "search" else s.something_different()
        page0, rows = s.rows_of(s.pages[0]), s.rows_of(s.shown)
        first.append([c.rows[page0].any() for c in cats])
        seen.append([c.rows[rows].any() for c in cats])
        takes.append(len(set(take[rows].tolist())))
        near = d[:, rows].min(axis=1)
        covered.append(float((near <= radius).mean()))
        nearest.append(float(near.mean()))
    return {"categories": {c.name: {"page_0": round(float(np.mean([f[i] for f in first])), 3),
                                    "seen_at_5": round(float(np.mean([v[i] for v in seen])), 3)}
                           for i, c in enumerate(cats)},
            "takes_shown": round(float(np.mean(takes)), 2), "takes": int(len(set(take.tolist()))),
            "covered": round(float(np.mean(covered)), 3), "nearest_shown": round(float(np.mean(nearest)), 3)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sessions", type=int, default=200)
    p.add_argument("--pages", type=int, default=6)
    p.add_argument("--library", choices=("salsa+bandai", "all", "generated"), default="salsa+bandai")
    p.add_argument("--db", type=Path, help="library file to build or reuse (default: a temporary one)")
    p.add_argument("--focus", default=DEFAULT_FOCUS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--press-sizes", type=int, nargs="+", metavar="N", help="time the unmarked presses instead")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--unmarked", type=Path, metavar="LIB", help="creators who never mark, on this library file")
    p.add_argument("--arm", choices=("search", "different"), default="search")
    a = p.parse_args(argv)
    if a.unmarked:
        from engine.library.store import Library

        with Library.open(a.unmarked) as lib:
            print(json.dumps(unmarked(lib, a.sessions, a.arm, a.seed, a.focus)))
        return 0
    if a.press_sizes:
        for n in a.press_sizes:
            r = press_cost(n, a.repeats, a.focus)
            print(f"{n:>7d} segments: plain pass {r['plain']:.1f} ms; " + "; ".join(
                f"{k} {v:.1f} ms = {v / r['plain']:.2f} passes" for k, v in r.items() if k not in ("n", "plain")))
        return 0
    if a.library == "generated":
        lib, minority = generated_library(a.seed)
        table = run(lib, minority, a.sessions, a.pages, a.focus, a.seed)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            lib, minority = real_library(a.db or Path(tmp) / "lib.sqlite", a.library)
            try:
                table = run(lib, minority, a.sessions, a.pages, a.focus, a.seed)
            finally:
                lib.close()
    print(json.dumps({"library": a.library, "segments": int(len(minority)), "minority_share":
                      round(float(minority.mean()), 3), "pages": a.pages, "sessions": a.sessions, "focus": a.focus,
                      "arms": table}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
