"""The page after marks on one body part (engine.search.near_page, docs/decisions/025): the six
most likely to hold one of the wanted move's nearest, a move near one already shown weighing little."""
from __future__ import annotations

import numpy as np

from engine.search import guided
from engine.search.near_page import NEAR_REACH, near_chance, neighbour_ranks, pick_near_page


def test_ranks_count_the_nearest_first_and_leave_the_move_itself_out():
    sims = np.array([[1.0, 0.2, 0.9, 0.5],
                     [0.2, 1.0, 0.1, 0.3],
                     [0.9, 0.1, 1.0, 0.8]])
    R = neighbour_ranks(sims, np.array([0, 1, 2]))
    np.testing.assert_array_equal(R[0], [-1, 2, 0, 1])
    np.testing.assert_array_equal(R[1], [1, -1, 2, 0])
    np.testing.assert_array_equal(R[2], [0, 2, -1, 1])
    q = near_chance(R)
    assert q[0, 0] == 1.0 and np.isclose(q[0, 2], 1.0) and np.isclose(q[0, 3], np.exp(-1 / NEAR_REACH))
    # a row with no column of its own (a move shown, compared with candidates) ranks every column
    np.testing.assert_array_equal(neighbour_ranks(sims[:1], np.array([-1])), [[0, 3, 1, 2]])


def _two_groups():
    """Two tight groups of three equally plausible moves, far apart; a move already
    shown sits right beside the first group (the nearest neighbour of each of its moves)."""
    sims = np.full((6, 6), 0.1)
    sims[:3, :3] = 0.8
    sims[3:, 3:] = 0.8
    np.fill_diagonal(sims, 1.0)
    shown = np.array([[0.95], [0.95], [0.95], [0.1], [0.1], [0.1]])
    return sims, shown, np.ones(6), np.full(6, -1)


def test_a_move_near_one_already_shown_is_passed_over():
    """Had the creator wanted a move of the first group, the move shown beside it would
    have been what they wanted: the page goes to the second group first. The guided
    pages' coverage (ties to the lower index) does not know what was shown."""
    sims, shown, w, twin = _two_groups()
    picks, gains = pick_near_page(sims, shown, w, np.zeros(6), 0.0, 1, twin)
    assert picks[0] >= 3 and gains[0] > 0
    old, _ = guided.pick_page(sims, w, np.zeros(6), 0.0, 1, twin)
    assert old[0] < 3
    # with nothing shown beside it the first group is as likely, and the lower index wins
    picks, _ = pick_near_page(sims, np.zeros((6, 0)), w, np.zeros(6), 0.0, 1, twin)
    assert picks[0] < 3


def test_the_page_spreads_over_the_groups_and_keeps_twins_apart():
    """One pick per group before a second in either (a pick covers its own group's
    nearest); a pick's mirror twin never joins it on the page; the music can outweigh."""
    sims, _, w, _ = _two_groups()
    picks, gains = pick_near_page(sims, np.zeros((6, 0)), w, np.zeros(6), 0.0, 2, np.full(6, -1))
    assert {p // 3 for p in picks} == {0, 1} and gains[0] >= gains[1] > 0
    twin = np.array([3, -1, -1, 0, -1, -1])
    picks, _ = pick_near_page(sims, np.zeros((6, 0)), w, np.zeros(6), 0.0, 2, twin)
    assert picks[0] == 0 and picks[1] != 3
    rel = np.array([0, 0, 0, 0, 0, 1.0])
    picks, _ = pick_near_page(sims, np.zeros((6, 0)), w, rel, 1.0, 1, np.full(6, -1))
    assert picks == [5]


def test_every_candidate_near_something_shown_falls_back_to_the_plausibility():
    sims, _, _, twin = _two_groups()
    shown = np.full((6, 1), 0.99)  # the nearest of every candidate
    w = np.array([0.1, 0.1, 0.1, 1.0, 1.0, 1.0])
    picks, _ = pick_near_page(sims, shown, w, np.zeros(6), 0.0, 1, twin)
    assert picks[0] >= 3
