"""What each dancer dances once the modes apply (issue 26, editor leftovers; no Qt):
``engine.project_group.danced_moves``, the rule the editor's timeline and candidate panel show
and the staging dances: followers on their leader's moves, mirrored twins, a canon's late bars,
a group move's members read on through their takes."""
from __future__ import annotations

from engine import project_group as pg

N_BARS = 8


def _moves(n):
    return [[100 * d + b for b in range(N_BARS)] for d in range(n)]


def _twin(s):
    return s + 10_000


def _chain(s, k):
    return s + 1_000 * k if k < 3 else None


def _danced(g, n=3):
    return [[x[0] for x in row] for row in pg.danced_moves(pg.check_group(g, n, N_BARS), _moves(n), _twin, _chain)]


def test_unison_and_mirror_dance_the_leaders_move_on_the_bar():
    g = pg.group_with_mode(pg.check_group({}, 3, N_BARS), 2, 4, [0, 1, 2], "mirror", leader=1, mirrored=[2])
    got = _danced(g)
    assert got[0][2:5] == [102, 103, 104]  # not mirrored: the leader's (dancer 1's) move
    assert got[2][2:5] == [_twin(s) for s in (102, 103, 104)]
    assert got[1] == _moves(3)[1] and got[0][:2] == [0, 1] and got[0][5:] == [5, 6, 7]
    full = pg.danced_moves(g, _moves(3), _twin, _chain)
    assert full[2][3] == (_twin(103), 1, 3, "mirror")  # the bar it comes from: the leader's
    assert full[1][3] == (103, 1, 3, "mirror") and full[0][6] == (6, 0, 6, "own")


def test_a_canon_dances_the_leaders_bar_that_fills_most_of_its_own():
    base = pg.check_group({}, 3, N_BARS)
    four = _danced(pg.group_with_mode(base, 2, 5, [0, 1, 2], "canon", canon_counts=4))
    assert four[1][2:6] == [1, 2, 3, 4] and four[2][2:6] == [0, 1, 2, 3]  # a bar late, two bars late
    assert four[1][6:] == [106, 107]  # its own again after the span
    two = _danced(pg.group_with_mode(base, 0, 5, [0, 1, 2], "canon", canon_counts=2))
    assert two[1][:3] == [0, 1, 2]  # half a bar late: the later half's bar
    assert two[2][:3] == [0, 0, 1]  # a bar late; before the song, the leader's first bar
    one = _danced(pg.group_with_mode(base, 0, 5, [0, 1, 2], "canon", canon_counts=1))
    assert one[2][:3] == [0, 1, 2] and one[1][:3] == [0, 1, 2]


def test_a_group_move_reads_its_members_on_and_a_canon_leader_is_followed_as_planned():
    g = pg.check_group({"modes": [{"first": 1, "last": 3, "dancers": [1, 2], "mode": "routine",
                                   "members": [7, 8]},
                                  {"first": 4, "last": 6, "dancers": [0, 1], "mode": "canon", "leader": 1,
                                   "canon_counts": 4}]}, 3, N_BARS)
    got = _danced(g)
    assert got[1][1:4] == [7, 1007, 2007] and got[2][1:4] == [8, 1008, 2008]
    assert got[0][4:7] == [2007, 104, 105]  # one bar late: bar 3 of its leader, a member's move


def test_a_span_of_dancers_the_moves_lack_says_nothing():
    g = pg.check_group({"modes": [{"first": 0, "last": 3, "dancers": [0, 2], "mode": "unison"}]}, 3, N_BARS)
    assert [[x[0] for x in row] for row in pg.danced_moves(g, _moves(2), _twin, _chain)] == _moves(2)
