"""The move map (engine/search/move_map.py): a layout that keeps Sim's neighbours near,
the same every time, stored with the library and updated when takes are added."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from engine.library.signatures import TRAJ_DIM, TRAJ_HARMONICS, TRAJ_POSE_DIM, TRAJ_SAMPLES
from engine.search import map_neighbours
from engine.search import move_map as mm
from engine.search.map_neighbours import exact_neighbours, neighbour_agreement, sim_neighbours
from engine.search.similarity import pair_similarity, similarity_matrix
from test_tempo_feedback import two_tempo_library  # noqa: F401  (a fixture: the same figures at two tempi)


def varied_moves(n: int, seed: int = 0, moves: int = 12) -> SimpleNamespace:
    """``n`` signatures around ``moves`` centres, each varied along two directions
    of its own (a move danced bigger or smaller, with more or less of a second
    move): neighbourhoods with a low-dimensional shape a plane can keep."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(moves, TRAJ_DIM))
    dirs = rng.normal(size=(moves, 2, TRAJ_DIM)) * 0.5
    which = rng.integers(moves, size=n)
    coef = rng.uniform(-1, 1, size=(n, 2))
    t = centres[which] + np.einsum("nk,nkd->nd", coef, dirs[which]) + 0.02 * rng.normal(size=(n, TRAJ_DIM))
    t = (t / np.linalg.norm(t, axis=1, keepdims=True)).astype(np.float32)
    return SimpleNamespace(traj=t, take=which)


def test_pair_similarity_is_the_diagonal_of_the_matrix():
    f = varied_moves(60, seed=3)
    a, b = np.arange(60), np.roll(np.arange(60), 5)
    want = np.diag(similarity_matrix(f, a, b, "moves", compiled=False))
    assert np.allclose(pair_similarity(f, a, b), want, atol=1e-5)
    assert np.all(pair_similarity(f, a, a) == 1.0)


def test_neighbour_lists_find_the_exact_nearest_moves():
    f = varied_moves(400, seed=1)
    rows = np.arange(0, 400, 7)
    idx, sim = sim_neighbours(f, 10)
    exact = exact_neighbours(f, rows)
    share = np.mean([len(set(idx[r]) & set(e)) / 10 for r, e in zip(rows, exact)])
    assert share >= 0.9
    assert np.all(np.diff(sim, axis=1) <= 0)  # nearest first
    assert not np.any(idx == np.arange(400)[:, None])  # never itself


def shifted_moves(n: int, seed: int = 0, moves: int = 40) -> SimpleNamespace:
    """``n`` signatures around ``moves`` centres, each shifted in time by up to
    3/8 beat: their plain cosine (the candidate step) misses many of the moves
    ``Sim`` (the best over shifts) finds nearest."""
    rng = np.random.default_rng(seed)
    P, H = TRAJ_POSE_DIM, TRAJ_HARMONICS
    c = rng.normal(size=(moves, TRAJ_DIM))
    c[:, :P] *= 0.3
    t = c[rng.integers(moves, size=n)] + 0.25 * rng.normal(size=(n, TRAJ_DIM))
    ang = 2 * np.pi * np.arange(1, H + 1)[None, :] * rng.uniform(-1.5, 1.5, size=n)[:, None] / TRAJ_SAMPLES
    h = t[:, P:].reshape(n, H, 2, P)
    co, si = np.cos(ang)[..., None], np.sin(ang)[..., None]
    re, im = h[:, :, 0].copy(), h[:, :, 1].copy()
    h[:, :, 0], h[:, :, 1] = re * co - im * si, re * si + im * co
    t[:, P:] = h.reshape(n, -1)
    return SimpleNamespace(traj=(t / np.linalg.norm(t, axis=1, keepdims=True)).astype(np.float32))


def test_the_neighbour_join_finds_the_moves_the_plain_cosine_missed(monkeypatch):
    f = shifted_moves(1500)
    rows = np.arange(0, 1500, 10)
    exact = exact_neighbours(f, rows)

    def found(idx):
        return np.mean([len(set(idx[r]) & set(e)) / 10 for r, e in zip(rows, exact)])

    monkeypatch.setattr(map_neighbours, "JOIN_ROUNDS", 0)
    alone, _ = sim_neighbours(f, 10)
    monkeypatch.setattr(map_neighbours, "JOIN_ROUNDS", 2)
    idx, sim = sim_neighbours(f, 10)
    assert found(alone) < 0.85  # (0.75)
    assert found(idx) >= 0.97  # (0.997)
    assert np.all(np.diff(sim, axis=1) <= 0) and not np.any(idx == np.arange(1500)[:, None])
    assert all(len(set(r)) == 10 for r in idx.tolist())  # each neighbour once
    assert np.allclose(sim, pair_similarity(f, np.repeat(np.arange(1500), 10), idx.ravel()).reshape(-1, 10))


def test_reverse_heads_are_the_rows_that_list_a_row():
    idx = np.array([[1, 2], [2, 0], [1, 3], [1, 0]])
    got = map_neighbours.reverse_heads(idx, 2)
    assert got.tolist() == [[1, 3], [0, 2], [0, 1], [2, -1]]
    assert map_neighbours.reverse_heads(idx, 1).tolist() == [[-1], [0], [1], [-1]]  # read from the lists' first entries


def test_joins_through_the_rows_that_list_a_move_find_large_groups_of_shifted_moves():
    """Groups of 150 moves alike once shifted, whose plain cosine finds a quarter of
    the nearest: the joins read each list's heads and the rows that list the move
    (NN-descent's reverse lists), until the lists settle (forward joins alone, two
    rounds: 0.51)."""
    f = shifted_moves(3000, moves=20)
    rows = np.arange(0, 3000, 10)
    exact = exact_neighbours(f, rows)
    idx, sim = sim_neighbours(f, 10)
    found = np.mean([len(set(idx[r]) & set(e)) / 10 for r, e in zip(rows, exact)])
    assert found >= 0.85, found  # (0.89)
    assert np.allclose(sim, pair_similarity(f, np.repeat(np.arange(3000), 10), idx.ravel()).reshape(-1, 10))


def test_uniform_affinities_are_the_symmetrised_neighbour_lists():
    idx = np.array([[1, 2], [0, 2], [0, 1], [0, 2]])
    P = mm.uniform_affinities(idx).toarray()
    assert np.isclose(P.sum(), 1.0) and np.allclose(P, P.T)
    assert np.isclose(P[3, 0], P[3, 2]) and np.isclose(P[0, 3], P[3, 0]) and P[3, 1] == 0
    assert np.isclose(P[0, 1], 2 * P[3, 0])  # 0 and 1 list each other: twice the weight of a one-way link


def test_layout_is_deterministic_and_keeps_neighbours_far_better_than_random():
    f = varied_moves(300, seed=2)
    xy = mm.lay_out(f)
    assert xy.shape == (300, 2) and xy.dtype == np.float32 and np.isfinite(xy).all()
    assert np.array_equal(xy, mm.lay_out(f))
    rows = np.arange(0, 300, 3)
    truth = exact_neighbours(f, rows)
    got = neighbour_agreement(xy, truth, rows)
    chance = neighbour_agreement(np.random.default_rng(0).random((300, 2)), truth, rows)
    assert chance < 0.1
    assert got >= 0.4 and got > 5 * chance


def test_the_layouts_last_step_keeps_more_of_each_moves_nearest_than_the_t_sne_alone(monkeypatch):
    from engine.search.map_refine import map_hits

    f = varied_moves(300, seed=3)
    idx, _ = sim_neighbours(f, 10)
    xy = mm.lay_out(f)
    monkeypatch.setattr(mm, "refined_layout", lambda xy, lists, **kw: np.asarray(xy, dtype=np.float64))
    alone = mm.lay_out(f)
    assert map_hits(xy, idx).mean() > map_hits(alone, idx).mean() + 0.2  # of 10 (here 9.56 against 9.17)
    rows = np.arange(0, 300, 3)
    truth = exact_neighbours(f, rows)
    assert neighbour_agreement(xy, truth, rows) > neighbour_agreement(alone, truth, rows) + 0.02  # 0.962, 0.927


def test_placing_new_moves_keeps_the_old_points_and_puts_the_new_near_their_like():
    f = varied_moves(320, seed=4)
    old = np.flatnonzero(f.take != 0)
    new = np.flatnonzero(f.take == 0)  # a move the old map has never seen ...
    near = np.flatnonzero(f.take == 1)[:10]
    f.traj[new[:10]] = f.traj[near] * 0.98 + 0.02 * f.traj[new[:10]]  # ... but ten copies of one it has
    f.traj[new[:10]] /= np.linalg.norm(f.traj[new[:10]], axis=1, keepdims=True)
    xy_old = mm.lay_out(SimpleNamespace(traj=f.traj[old]))
    placed = mm.place_new(f, xy_old, old, new)
    at = {int(r): i for i, r in enumerate(old)}
    # the ten near-copies land by the moves they copy (within a tenth of the map's size) ...
    size = np.ptp(xy_old, axis=0).max()
    gaps = np.linalg.norm(placed[:10] - xy_old[[at[int(r)] for r in near]], axis=1)
    assert np.median(gaps) < 0.1 * size
    # ... and the new move's other segments keep each other as neighbours more than chance does
    full = np.empty((len(f.traj), 2), np.float32)
    full[old], full[new] = xy_old, placed
    rows = new[10:]
    truth = exact_neighbours(f, rows)
    assert neighbour_agreement(full, truth, rows) > 5 * neighbour_agreement(np.random.default_rng(1).random(full.shape),
                                                                            truth, rows)


def test_update_keeps_old_points_near_and_relays_when_most_is_new():
    from engine.search.map_update import OLD_REACH

    f = varied_moves(300, seed=5)
    ids = np.arange(100, 400)
    first = mm.update_map(SimpleNamespace(traj=f.traj[:240]), ids[:240], None, "r1")
    assert first.placed == 0 and first.lists.shape == (240, 10)
    grown = mm.update_map(f, ids, first, "r2")
    assert grown.placed == 60 and not grown.relaid
    # old points whose lists the new moves did not enter move by exactly 0, the others a little
    same = (np.sort(grown.lists[:240], axis=1) == np.sort(first.lists, axis=1)).all(axis=1)
    assert same.any() and not same.all()
    assert np.array_equal(grown.xy[:240][same], first.xy[same])
    gap = np.linalg.norm(grown.xy[:240] - first.xy, axis=1)
    assert gap.max() <= OLD_REACH * np.ptp(first.xy, axis=0).max() * 1.001
    # segments gone are dropped; the lists that held them are filled again (map rows of the
    # segments left), and the points whose lists did not change keep their places
    fewer = mm.update_map(SimpleNamespace(traj=f.traj[50:]), ids[50:], grown, "r3")
    assert fewer.lists.min() >= 0 and fewer.lists.max() < 250 and fewer.placed == grown.placed
    lost = (grown.lists[50:] < 50).any(axis=1)
    same = (np.sort(fewer.lists, axis=1) == np.sort(grown.lists[50:] - 50, axis=1)).all(axis=1)
    assert lost.any() and not (same & lost).any()
    assert np.array_equal(fewer.xy[same], grown.xy[50:][same])
    small = mm.update_map(SimpleNamespace(traj=f.traj[:100]), ids[:100], None, "s")
    relaid = mm.update_map(f, ids, small, "s2")
    assert relaid.relaid and relaid.placed == 0


def test_regions_of_the_map():
    m = mm.MoveMap(np.arange(5), np.array([[0, 0], [1, 0], [0, 1], [5, 5], [0.4, 0.4]], np.float32), "r")
    assert m.rows_near((0.1, 0.1), 2).tolist() == [0, 4]
    assert m.rows_in([(-0.5, -0.5), (2, -0.5), (-0.5, 2)]).tolist() == [0, 1, 2, 4]
    assert m.rows_in([(2, 2), (6, 2), (6, 6), (2, 6)]).tolist() == [3]
    assert m.rows_in([(0, 0), (1, 1)]).tolist() == []


@pytest.fixture
def library(tmp_path):
    from engine.library.store import Library
    from test_motion_beats import periodic_motion

    lib = Library.open(tmp_path / "lib.sqlite")
    for i in range(4):
        lib.add_take(periodic_motion(100.0 + 10 * i, seconds=12.0, fps=60.0, seed=i), f"/generated/t{i}.bvh",
                     bpm=100.0 + 10 * i)
    yield lib
    lib.close()


def test_the_map_is_stored_with_the_library_and_updated_when_a_take_is_added(library, monkeypatch):
    from test_motion_beats import periodic_motion

    first = mm.move_map(library)
    assert np.array_equal(first.ids, library.ids) and first.revision == library.revision

    def no_layout(*a, **k):
        raise AssertionError("laid out again")

    monkeypatch.setattr(mm, "laid_out", no_layout)
    again = mm.move_map(library)  # read back, not computed
    assert np.array_equal(again.xy, first.xy) and np.array_equal(again.lists, first.lists)
    n = len(library)
    library.add_take(periodic_motion(140.0, seconds=8.0, fps=60.0, seed=9), "/generated/new.bvh", bpm=140.0)
    grown = mm.move_map(library)  # placed against the old map and refined, never laid out whole
    assert len(grown) == len(library) > n and grown.placed == len(library) - n
    held = (np.sort(grown.lists[:n], axis=1) == np.sort(first.lists, axis=1)).all(axis=1)
    assert np.array_equal(grown.xy[:n][held], first.xy[held])
    assert mm.stored_map(library).revision == library.revision


# ---------------------------------------------------------------- the search's side
@pytest.mark.parametrize("focus", ["quick", "paper"])
def test_a_page_from_a_region_is_a_press_that_keeps_the_marks_and_replays(focus):
    from engine.search.session import SearchSession
    from test_search import synthetic_library

    lib = synthetic_library(400, seed=3, clusters=8, twins=True)
    s = SearchSession(lib, 0.4, focus=focus, measure="moves")
    page = s.first_page()
    region = [int(i) for i in lib.ids[100:160]]
    got = s.region_page(region, good=[page[0]], bad=[page[1]])
    assert len(got) == 6 and set(got) <= set(region) and s.k == 1
    assert s.good == [page[0]] and s.bad == [page[1]]
    assert not set(got) & set(page)
    again = SearchSession.from_json(s.to_json(), lib)
    assert again.search() == s.copy().search()  # the replay gives the same next page
    # a region smaller than a page: all of it, shown moves included (the creator asked for there)
    small = [got[0], int(lib.ids[300])]
    assert set(s.region_page(small)) == set(small)
    with pytest.raises(ValueError):
        s.region_page([])


def test_the_preference_follows_the_good_mark_and_is_zero_for_shown_moves():
    from engine.search.session import SearchSession
    from engine.search.similarity import similarity_rows
    from test_search import synthetic_library

    lib = synthetic_library(400, seed=4, clusters=8)
    s = SearchSession(lib, 0.5, focus="quick", measure="moves")
    page = s.first_page()
    s.search(good=[page[0]])
    pref = s.preference()
    assert pref.shape == (400,) and pref.dtype == np.float32
    assert pref.min() >= 0 and pref.max() == 1.0
    shown = s.rows_of(s.shown)
    assert np.all(pref[shown] == 0)
    sim = similarity_rows(lib.features, s.rows_of([page[0]]), "moves")[:, 0]
    unshown = np.setdiff1d(np.arange(400), shown)
    near = unshown[sim[unshown] >= np.quantile(sim[unshown], 0.9)]
    far = unshown[sim[unshown] <= np.quantile(sim[unshown], 0.5)]
    assert pref[near].mean() > pref[far].mean() + 0.2


def test_the_preference_is_the_next_pages_score_with_the_learned_tempo_and_the_filter(two_tempo_library):
    """The heat is the score that ranks the next page: once the Good marks have taught the
    session a tempo (engine.search.tempo_feedback), the moves at that tempo are hotter than
    their twins at the other, which ``Sim`` alone cannot tell apart; moves the filter keeps
    out are as cold as shown ones (the next page cannot come from them)."""
    from engine.search.filters import SearchFilter
    from engine.search.guided_page import tempo_term
    from engine.search.session import SearchSession

    lib, fast = two_tempo_library
    s = SearchSession(lib, 0.5)
    s.first_page()
    for _ in range(3):  # each page's fast moves marked Good, three at most
        s.search(good=[i for i in s.page if fast[s.rows_of([i])[0]]][:3])
    assert tempo_term(s)[1] > 0  # the tempo term is on
    pref = s.preference()
    unshown = np.setdiff1d(np.arange(len(fast)), s.rows_of(s.shown))
    hot_fast, hot_slow = pref[unshown[fast[unshown]]].mean(), pref[unshown[~fast[unshown]]].mean()
    assert hot_fast > 0.02 and hot_fast > 10 * hot_slow, (hot_fast, hot_slow)
    takes = sorted({int(t) for t in np.asarray(lib.features.take)[unshown]})
    s.set_filter(SearchFilter(takes=tuple(takes[:2])))
    pref = s.preference()
    kept_out = ~s._allowed
    assert kept_out.any() and np.all(pref[kept_out] == 0) and pref.max() == 1.0


def test_without_opentsne_scikit_learns_t_sne_lays_it_out(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "openTSNE", None)  # ``import openTSNE`` raises ImportError
    f = varied_moves(300, seed=2)
    xy = mm.lay_out(f)
    assert xy.shape == (300, 2) and np.isfinite(xy).all()
    rows = np.arange(0, 300, 3)
    truth = exact_neighbours(f, rows)
    chance = neighbour_agreement(np.random.default_rng(0).random((300, 2)), truth, rows)
    assert neighbour_agreement(xy, truth, rows) > 5 * chance
