"""First pages that cover the library, and Something different (issue 25 items 2 and 3)."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from engine.search.pages import SearchPages
from engine.search.session import SearchSession
from engine.search.similarity import similarity_matrix
from test_search import synthetic_library


def two_styles(n=300, share=0.25, seed=0, dim=432):
    """"moves" features of two styles: a majority over 10 moves, a minority over 3
    moves elsewhere and quieter than the majority (what the bar's loudness alone
    would never reach from a loud bar)."""
    rng = np.random.default_rng(seed)
    m = int(n * share)
    major, minor = rng.normal(size=(10, dim)), rng.normal(size=(3, dim)) + 1.5 * rng.normal(size=dim)
    traj = np.concatenate([major[rng.integers(10, size=n - m)] + 0.5 * rng.normal(size=(n - m, dim)),
                           minor[rng.integers(3, size=m)] + 0.5 * rng.normal(size=(m, dim))]).astype(np.float32)
    traj /= np.linalg.norm(traj, axis=1, keepdims=True)
    loud = np.concatenate([0.4 + 0.6 * rng.random(n - m), 0.5 * rng.random(m)])
    feats = SimpleNamespace(traj=traj, intensity_norm=(np.argsort(np.argsort(loud)) / (n - 1)).astype(np.float32),
                            mirror_row=np.full(n, -1, np.int64))
    return SimpleNamespace(ids=np.arange(5, n + 5, dtype=np.int64), features=feats), np.arange(n) >= n - m


def distances(lib):
    n = len(lib.ids)
    return 1.0 - similarity_matrix(lib.features, np.arange(n), np.arange(n), "moves").astype(np.float64)


def test_search_with_nothing_marked_reaches_a_quiet_minority_style_from_a_loud_bar():
    """On main the first page followed the bar's loudness and an unmarked Search
    mostly showed the same region again: from a loud bar the quiet minority (25%)
    was seen within 6 pages in a minority of sessions. Now in all of them."""
    lib, minority = two_styles()
    seen = []
    for bar in np.linspace(0.6, 1.0, 9):
        s = SearchSession(lib, float(bar), measure="moves")
        pages = [s.first_page()] + [s.search() for _ in range(5)]
        seen.append(any(minority[s.rows_of(p)].any() for p in pages))
    assert np.mean(seen) >= 0.95, seen


def test_a_first_page_spreads_over_regions_and_keeps_to_the_loudness():
    """No two moves of a first page, and no move of the page after an unmarked
    Search and one of the first page, are nearer than the library's median
    nearest-neighbour distance (on main, from a quiet bar: two first-page moves
    at 0.19 against 0.44, and page 1 had six of six near page 0), and the first
    page comes from the moves that fit the bar best (the top half at ρ = 0.5)."""
    lib, _ = two_styles()
    d = distances(lib)
    near = np.median((d + 2 * np.eye(len(d))).min(axis=1))
    for bar in (0.1, 0.5, 0.9):
        s = SearchSession(lib, bar, measure="moves")
        rows = s.rows_of(s.first_page())
        pair = d[np.ix_(rows, rows)] + 2 * np.eye(len(rows))
        assert pair.min() >= near, (bar, pair.min(), near)
        fit = 1.0 - np.abs(bar - lib.features.intensity_norm)
        assert fit[rows].min() >= np.median(fit) - 1e-6
        second = s.rows_of(s.search())
        assert d[np.ix_(second, rows)].min() >= near, bar
        assert {s.reason(i)[0] for i in s.page} == {"new"}


@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_something_different_is_far_from_all_shown_keeps_the_marks_and_replays(focus):
    lib = synthetic_library(200, seed=5, clusters=5, twins=True)
    d = distances(lib)
    s = SearchSession(lib, 0.4, measure="moves", focus=focus)
    s.first_page()
    s.search(good=[s.page[0]])
    marked, page_mark = list(s.good), s.page[1]
    shown = s.rows_of(s.shown)
    unshown = np.setdiff1d(np.arange(len(d)), np.concatenate([shown, lib.features.mirror_row[shown]]))
    far = d[np.ix_(unshown, shown)].min(axis=1)
    before = s.copy()
    page = s.something_different(good=[page_mark])
    assert s.good == marked + [page_mark] and s.k == 2
    assert not set(page) & set(before.shown)  # never a move already shown for this bar
    got = d[np.ix_(s.rows_of(page), shown)].min(axis=1)
    assert got.min() >= np.median(far) - 1e-6
    restored = SearchSession.from_json(json.loads(json.dumps(s.to_json())), lib)
    assert restored.page == s.page and restored.good == s.good
    assert restored.search() == s.search()  # the next Search ranks with all the marks again
    assert s.good == marked + [page_mark]


def test_pages_never_repeat_a_move_for_the_bar():
    lib = synthetic_library(120, seed=6, clusters=4, twins=True)
    s = SearchSession(lib, 0.7, measure="moves")
    s.first_page()
    for k in range(8):
        if k % 3 == 0:
            s.something_different()
        elif k % 3 == 1:
            s.search(good=[s.page[-1]])
        else:
            s.search()
    assert len(s.shown) == len(set(s.shown))
    rows = set(s.rows_of(s.shown).tolist())
    assert not rows & {int(lib.features.mirror_row[r]) for r in rows}  # nor its mirror twin


def test_search_pages_press_different_leaves_the_entry_whole():
    lib = synthetic_library(150, seed=7, clusters=4)
    pages = SearchPages()
    entry = pages.first(lib, 0.5, rho=0.5, page_size=6, measure="moves", focus="quick")
    marked = entry.with_marks([entry.page[2]], [entry.page[3]])
    want = marked.session(lib).copy().something_different(good=[entry.page[2]], bad=[entry.page[3]])
    after = pages.press(marked, lib, different=True)
    assert after.page == want and after.good == [entry.page[2]] and after.k == 1
    assert marked.k == 0 and marked.page == entry.page  # the value before the press (an undo) is whole
    with pytest.raises(ValueError):
        pages.press(marked, lib, different=True, more_like=entry.page[0])


def takes_library(seed=0, per_take=12, dim=96):
    """Eight takes of ``per_take`` moves: takes 0-3 danced in one style (their moves one
    cloud that ``Sim`` cannot split by take), 4-6 of moves unlike each other, and 7 of
    the first four's style but the quietest of the library (from a loud bar the first
    page's music term never picks it)."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(6, dim))
    traj, loud = [], []
    for t in range(8):
        sparse = t in (4, 5, 6)
        traj.append(rng.normal(size=(per_take, dim)) if sparse
                    else centres[rng.integers(6, size=per_take)] + 0.6 * rng.normal(size=(per_take, dim)))
        loud.append(0.1 * rng.random(per_take) if t == 7 else 0.3 + 0.7 * rng.random(per_take))
    traj = np.concatenate(traj).astype(np.float32)
    traj /= np.linalg.norm(traj, axis=1, keepdims=True)
    loud = np.concatenate(loud)
    n = len(loud)
    feats = SimpleNamespace(traj=traj, intensity_norm=(np.argsort(np.argsort(loud)) / (n - 1)).astype(np.float32),
                            mirror_row=np.full(n, -1, np.int64), take=np.repeat(np.arange(20, 28), per_take))
    return SimpleNamespace(ids=np.arange(3, n + 3, dtype=np.int64), features=feats)


def without_takes(lib):
    feats = SimpleNamespace(**{k: v for k, v in vars(lib.features).items() if k != "take"})
    return SimpleNamespace(ids=lib.ids, features=feats)


@pytest.mark.parametrize("seed", range(5))
def test_unmarked_pages_after_the_first_reach_every_take_and_never_repeat(seed):
    """Pressing Search with nothing marked, the pages after the first come from the
    takes shown least: all eight are on pages 0-2, the quiet one (never on a loud
    bar's first page) among them, and no move comes twice. On main the coverage
    alone picked the same moves for every creator: over these five libraries and
    three bars, six pages never showed the quiet take, and missed one to three
    takes each time (docs/decisions/032)."""
    lib = takes_library(seed)
    take = lib.features.take
    for bar in (0.7, 0.85, 1.0):
        s = SearchSession(lib, bar, measure="moves")
        s.first_page()
        for _ in range(5):
            s.search()
        rows = [s.rows_of(p) for p in s.pages]
        assert not (take[rows[0]] == 27).any()  # the first page keeps to the loudness
        assert set(take[np.concatenate(rows[:3])].tolist()) == set(range(20, 28)), bar
        assert len(s.shown) == len(set(s.shown)) == 36


def test_the_first_page_and_the_pages_after_a_mark_do_not_read_the_takes():
    """Only the later unmarked pages do: the first page, and the guided pages once
    something is marked Good, are the same without the takes known."""
    lib = takes_library(1)
    for bar in (0.2, 0.9):
        a, b = SearchSession(lib, bar, measure="moves"), SearchSession(without_takes(lib), bar, measure="moves")
        assert a.first_page() == b.first_page()
        for k in range(3):
            mark = [a.page[k]]
            assert a.search(good=mark) == b.search(good=mark)
        assert a.search() == b.search()  # nothing new marked, but the marks stand: a guided page


def test_a_page_may_take_several_moves_of_a_take_not_shown_yet():
    """The counts are the bar's before the page: two far-apart moves of a take not
    shown yet both come before a cluster of a take shown once that would cover more
    (a routine's lead and follow, near copies, both on the page that first shows it)."""
    from engine.search.guided import spread_page

    dist = np.full((5, 5), 0.9)
    dist[2:, 2:] = 0.3
    np.fill_diagonal(dist, 0.0)
    take, shown = np.array([0, 0, 1, 1, 1]), np.array([0, 1])
    args = (1.0 - dist, np.ones(5), np.ones(5), 2, np.full(5, -1))
    assert spread_page(*args, take, shown) == [0, 1]
    assert spread_page(*args) == [2, 0]  # without the takes: the cluster's coverer first
