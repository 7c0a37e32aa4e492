"""New takes on a stored move map (engine/search/map_update.py, docs/decisions/039): the
neighbour lists are stored with the map and grown, and the new points are refined with the
old ones whose lists they enter, without laying the map out again."""
from __future__ import annotations

import sqlite3
from types import SimpleNamespace

import numpy as np
import pytest

from engine.library.store import Library
from engine.search import map_update as mu
from engine.search import move_map as mm
from engine.search.map_neighbours import (exact_neighbours, neighbour_agreement, offered_neighbours, ranked_candidates,
                                          sim_neighbours)
from engine.search.similarity import pair_similarity
from test_motion_beats import periodic_motion
from test_move_map import library, varied_moves  # noqa: F401  (library: four generated takes, a fixture)

V1_NAMES = ("move_map_ids", "move_map_xy", "move_map_revision", "move_map_placed")


def test_offers_nearer_than_a_rows_kth_are_taken_in_once_and_holes_filled_first():
    idx = np.array([[1, 2, -1], [0, 2, 3], [0, 1, 3], [2, 1, 0]])
    sim = np.array([[0.9, 0.5, -np.inf], [0.9, 0.8, 0.3], [0.5, 0.8, 0.4], [0.4, 0.3, 0.2]], np.float32)
    # row 0 is offered 3 twice (the better Sim kept) and itself; row 1 is offered 3 below its 3rd
    got, s, changed = offered_neighbours(idx, sim, [0, 0, 0, 1, 3], [3, 3, 0, 3, 1], [0.6, 0.7, 1.0, 0.1, 0.3])
    assert got[0].tolist() == [1, 3, 2] and np.allclose(s[0], [0.9, 0.7, 0.5])
    assert got[1].tolist() == [0, 2, 3] and got[3].tolist() == [2, 1, 0]  # nothing nearer: as they were
    assert changed.tolist() == [True, False, False, False]


def _held_out(n=1200, seed=7):
    """A generated library (takes of 20 segments), its last three takes new."""
    f = varied_moves(n, seed=seed, moves=30)
    take = np.arange(n) // 20
    new = np.flatnonzero(take >= take.max() - 2)
    old = np.setdiff1d(np.arange(n), new)
    order = np.concatenate([old, new])  # the library's rows: the old takes first, as an import adds them
    return SimpleNamespace(traj=f.traj[order]), len(old), np.arange(1, n + 1)


def test_the_grown_lists_are_the_whole_librarys_and_the_update_beats_plain_placement():
    f, n_old, ids = _held_out()
    N = len(ids)
    first = mm.update_map(SimpleNamespace(traj=f.traj[:n_old]), ids[:n_old], None, "r1")
    grown = mm.update_map(f, ids, first, "r2")
    plain = mm.update_map(f, ids, mm.MoveMap(first.ids, first.xy, "r1"), "r2")  # a map without lists
    assert plain.lists is None and np.array_equal(plain.xy[:n_old], first.xy)
    whole, _ = sim_neighbours(f, 10)
    found = np.mean([len(set(a) & set(b)) / 10 for a, b in zip(grown.lists.tolist(), whole.tolist())])
    assert found >= 0.97  # (1.0)
    assert np.allclose(grown.list_sims, pair_similarity(f, np.repeat(np.arange(N), 10),
                                                        grown.lists.ravel()).reshape(N, 10), atol=1e-6)
    new = np.arange(n_old, N)
    truth = exact_neighbours(f, new)
    refined, placed = neighbour_agreement(grown.xy, truth, new), neighbour_agreement(plain.xy, truth, new)
    assert refined > placed + 0.03, (refined, placed)  # (0.92 against 0.85; laid out whole 0.93)
    rows = np.arange(0, N, 4)
    every = exact_neighbours(f, rows)
    assert neighbour_agreement(grown.xy, every, rows) > neighbour_agreement(plain.xy, every, rows)
    moved = np.linalg.norm(grown.xy[:n_old] - first.xy, axis=1)
    assert 0 < (moved > 0).mean() < 0.3  # most of the old map stays exactly where it was (0.12 moved)
    assert moved.max() <= mu.OLD_REACH * np.ptp(first.xy, axis=0).max() * 1.001


def _no(what):
    def refuse(*a, **k):
        raise AssertionError(what)
    return refuse


def _coherent(m, lib):
    """The map is the library's: its rows, its revision, lists of its own rows with their ``Sim``."""
    assert np.array_equal(m.ids, lib.ids) and m.revision == lib.revision
    N = len(m.ids)
    assert m.lists.shape == (N, 10) and m.lists.min() >= 0 and m.lists.max() < N
    assert not (m.lists == np.arange(N)[:, None]).any() and all(len(set(r)) == 10 for r in m.lists.tolist())
    sims = pair_similarity(lib.features, np.repeat(np.arange(N), 10), m.lists.ravel()).reshape(N, 10)
    assert np.allclose(m.list_sims, sims, atol=1e-6)


def test_the_stored_lists_survive_save_and_reopen(library, monkeypatch):
    first = mm.move_map(library)
    _coherent(first, library)
    path = library.path
    library.close()
    again = Library.open(path)
    try:
        monkeypatch.setattr(mm, "laid_out", _no("laid out again"))
        monkeypatch.setattr(mm, "refined_update", _no("updated"))
        back = mm.move_map(again)  # read back as it was stored
        assert np.array_equal(back.xy, first.xy) and np.array_equal(back.lists, first.lists)
        assert np.array_equal(back.list_sims, first.list_sims) and back.revision == again.revision
        monkeypatch.undo()
        n = len(again)
        again.add_take(periodic_motion(140.0, seconds=8.0, fps=60.0, seed=9), "/generated/new.bvh", bpm=140.0)
        monkeypatch.setattr(mm, "laid_out", _no("laid out again"))
        grown = mm.move_map(again)  # the reopened lists are grown: placed and refined, never laid out whole
        _coherent(grown, again)
        assert grown.placed == len(again) - n
        _coherent(mm.stored_map(again), again)
    finally:
        again.close()


def _as_format_1(lib):
    """The library as the program before record 039 left it: the map's four arrays, no lists."""
    with sqlite3.connect(lib.path) as db:
        db.execute("DELETE FROM arrays WHERE name LIKE 'move_map_%' AND name NOT IN (?, ?, ?, ?)", V1_NAMES)


def test_an_old_library_without_lists_opens_and_updates_by_placement_as_before(library, monkeypatch):
    first = mm.move_map(library)
    _as_format_1(library)
    old = mm.stored_map(library)
    assert old.lists is None and np.array_equal(old.xy, first.xy)  # it still opens, positions and all
    n = len(library)
    library.add_take(periodic_motion(140.0, seconds=8.0, fps=60.0, seed=9), "/generated/new.bvh", bpm=140.0)
    monkeypatch.setattr(mm, "laid_out", _no("laid out again"))
    monkeypatch.setattr(mm, "refined_update", _no("refined without lists"))
    grown = mm.move_map(library)
    assert np.array_equal(grown.xy[:n], first.xy) and grown.placed == len(library) - n  # placed only
    stored = mm.stored_map(library)
    assert stored.lists is None and np.array_equal(stored.xy, grown.xy) and stored.revision == library.revision


def test_lists_an_older_program_left_for_another_revision_are_not_read(library):
    first = mm.move_map(library)
    # an older program places a new take and stores the map's four arrays again, the lists untouched
    library.add_take(periodic_motion(140.0, seconds=8.0, fps=60.0, seed=9), "/generated/new.bvh", bpm=140.0)
    m = mm.update_map(library.features, library.ids, mm.MoveMap(first.ids, first.xy, first.revision),
                      library.revision)
    for name, a in zip(V1_NAMES, (m.ids, m.xy, np.frombuffer(m.revision.encode(), np.uint8), np.array([m.placed]))):
        library.store_array(name, mm.STORE_KEY, a)
    got = mm.stored_map(library)
    assert got.lists is None and np.array_equal(got.xy, m.xy)


def test_a_take_cut_again_and_its_undo_keep_the_map_and_its_lists_coherent(library):
    mm.move_map(library)
    take = library.takes[1].id
    before = library.take_cut(take)
    library.recut_take(take, 125.0, 0.1)  # Fix tempo…: the take's segments go, new ones come
    recut = mm.move_map(library)
    _coherent(recut, library)
    assert not recut.relaid
    library.restore_cut(before)  # its undo: the old segments back, ids and all
    undone = mm.move_map(library)
    _coherent(undone, library)
    assert mm.stored_map(library).revision == library.revision


def test_new_points_are_placed_by_the_medoid_of_their_listed_moves_and_islands_by_their_nearest_old(monkeypatch):
    monkeypatch.setattr(mu, "SPREAD", 0.0)  # the medoids themselves
    f = varied_moves(40, seed=2)
    traj = f.traj[:8].copy()
    traj[6], traj[7] = traj[1], traj[2]  # the island's moves: copies of old moves 1 and 2
    xy = np.zeros((8, 2))
    xy[:4] = [[0, 0], [10, 0], [10, 1], [11, 0]]
    idx = np.array([[1, 2, 3, -1]] * 4 + [[0, 1, 2, 3], [4, 3, -1, -1], [7, -1, -1, -1], [6, -1, -1, -1]])
    sim = np.array([[0.9, 0.8, 0.7, -np.inf]] * 4 + [[0.9, 0.89, 0.88, 0.87], [0.9, 0.8, -np.inf, -np.inf]]
                   + [[0.9, -np.inf, -np.inf, -np.inf]] * 2, np.float32)
    got = mu.placed_from_lists(SimpleNamespace(traj=traj), xy, idx, sim, np.arange(8) >= 4)
    assert np.array_equal(got[:4], xy[:4])  # old points stay
    # its nearest move alone at (0, 0), three more in a group at x 10–11: it lands in the group, on
    # the one nearest the others (the weighted mean would put it between, at x = 7.6)
    assert np.allclose(got[4], xy[1])
    assert np.allclose(got[5], xy[3])  # its listed new move not placed when it was: its old one only
    # 6 and 7 list only each other: each by the medoid of its 3 nearest old moves found
    found, found_sim = ranked_candidates(SimpleNamespace(traj=traj), np.array([6, 7]), np.arange(4), 4)
    for row, top, s_old in zip((6, 7), found, found_sim):
        d = -np.log(np.minimum(s_old.astype(np.float64), 1.0))
        w = np.exp(-(d - d[0]) / (d[2] - d[0]))
        cost = [(w * np.linalg.norm(xy[top] - xy[t], axis=1)).sum() for t in top]
        assert top[0] == row - 5 and np.allclose(got[row], xy[top[int(np.argmin(cost))]])


def test_a_group_of_new_moves_that_list_only_each_other_lands_by_its_nearest_old_moves_not_on_one_spot():
    f, n_old, ids = _held_out(600, seed=3)
    N = len(ids)
    old_traj = f.traj[:n_old]
    like = 7  # the new takes: variations of one move beside an old one, nearer each other than it
    rng = np.random.default_rng(0)
    centre = old_traj[like] + 0.05 * rng.normal(size=old_traj.shape[1]) / np.sqrt(old_traj.shape[1])
    f.traj[n_old:] = centre + 0.001 * rng.normal(size=(N - n_old, f.traj.shape[1])) / np.sqrt(old_traj.shape[1])
    f.traj[n_old:] /= np.linalg.norm(f.traj[n_old:], axis=1, keepdims=True)
    first = mm.update_map(SimpleNamespace(traj=old_traj), ids[:n_old], None, "r1")
    grown = mm.update_map(f, ids, first, "r2")
    assert (grown.lists[n_old:] >= n_old).all()  # an island: no new row lists an old move
    size = np.ptp(first.xy, axis=0).max()
    assert np.median(np.linalg.norm(grown.xy[n_old:] - first.xy[like], axis=1)) < 0.1 * size
    assert len(np.unique(np.round(grown.xy[n_old:], 6), axis=0)) == N - n_old  # none on another's spot (main: 58)


def test_an_update_with_lists_reads_them_and_runs_no_second_search_nor_opentsnes_transform(monkeypatch):
    f, n_old, ids = _held_out()
    first = mm.update_map(SimpleNamespace(traj=f.traj[:n_old]), ids[:n_old], None, "r1")
    monkeypatch.setattr(mm, "place_new", _no("placed by openTSNE's transform"))
    monkeypatch.setattr(mm, "sim_neighbours", _no("a second search for the new rows' nearest old moves"))
    grown = mm.update_map(f, ids, first, "r2")
    new = np.arange(n_old, len(ids))
    truth = exact_neighbours(f, new)
    assert neighbour_agreement(grown.xy, truth, new) >= 0.85  # (0.9; openTSNE's transform and the step 0.92)
