"""Group moves among the group's edits (issue 26; no Qt): a mode set over part of a group move, a
group move over part of another mode or another group move, dancers removed or reordered. Every
result is a group ``check_group`` accepts as it is, no dancer is in two spans on a bar, and every
bar left in a group move still has each of its dancers dance the move the group move gave it
there (a part cut off keeps members: the moves at its own first bar).

Moves here are made up (``take × 100 + index``, ``CHAIN`` the next one in the take), then the
real chain of the generated trio (``engine.group.modes.successor``)."""
from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from engine import project_group as pg

N_DANCERS, N_BARS, TAKE_LEN = 4, 14, 40


def CHAIN(move: int, k: int):
    """The made-up take's move ``k`` bars on, None past its end."""
    return move + k if move % 100 + k < TAKE_LEN else None


def _routine(first, last, dancers, start=0) -> dict:
    """A group move on ``dancers`` (dancer ``d`` dances take ``d + 1`` from index ``start``)."""
    return {"first": first, "last": last, "dancers": list(dancers), "mode": "routine", "leader": dancers[0],
            "mirrored": [], "canon_counts": 1, "members": [(d + 1) * 100 + start for d in dancers]}


def _danced(g: dict) -> dict:
    """(dancer, bar) -> the move a group move has it dance there; checks no dancer is in two spans."""
    out = {}
    for b in range(N_BARS):
        for d in range(N_DANCERS):
            spans = [s for s in g["modes"] if s["first"] <= b <= s["last"] and d in s["dancers"]]
            assert len(spans) <= 1, f"dancer {d} is in two spans on bar {b}: {spans}"
            if spans and spans[0]["mode"] == "routine":
                s = spans[0]
                out[d, b] = CHAIN(s["members"][s["dancers"].index(d)], b - s["first"])
    return out


def _checked(g: dict, n=N_DANCERS) -> dict:
    assert pg.check_group(g, n, N_BARS) == g, "a group the file reader refuses or changes"
    return g


def test_a_mode_over_the_middle_of_a_group_move_leaves_two_parts_with_their_own_members():
    g = _checked(pg.check_group({"modes": [_routine(2, 9, [0, 1, 2])]}, N_DANCERS, N_BARS))
    cut = _checked(pg.group_with_mode(g, 5, 6, range(N_DANCERS), "unison", leader=3, chain=CHAIN))
    before, after = [s for s in cut["modes"] if s["mode"] == "routine"]
    assert (before["first"], before["last"], before["members"]) == (2, 4, [100, 200, 300])
    assert (after["first"], after["last"], after["members"]) == (7, 9, [105, 205, 305]), \
        "the part after dances on from where the takes are at its first bar"
    assert {k: v for k, v in _danced(cut).items()} == {k: v for k, v in _danced(g).items() if not 5 <= k[1] <= 6}
    # one member taken out of the middle: the others stay a group move there
    two = _checked(pg.group_with_mode(g, 4, 5, [1], "own", chain=CHAIN))
    mid, = [s for s in two["modes"] if s["first"] == 4]
    assert (mid["dancers"], mid["leader"], mid["members"]) == ([0, 2], 0, [102, 302])
    # without the takes' chain the later parts cannot say their members: they go, nothing invalid is left
    blind = _checked(pg.group_with_mode(g, 5, 6, range(N_DANCERS), "unison"))
    assert [(s["first"], s["last"]) for s in blind["modes"] if s["mode"] == "routine"] == [(2, 4)]


def test_a_group_move_over_part_of_other_modes_cuts_them():
    g = pg.check_group({}, N_DANCERS, N_BARS)
    g = pg.group_with_mode(g, 0, 13, range(N_DANCERS), "unison", leader=0)
    g = _checked(pg.group_with_group_move(g, _routine(3, 8, [0, 1, 2]), chain=CHAIN))
    spans = sorted((s["first"], s["last"], s["mode"], tuple(s["dancers"])) for s in g["modes"])
    # dancer 3 alone on bars 3-8 dances its own moves: a span of one says nothing
    assert spans == [(0, 2, "unison", (0, 1, 2, 3)), (3, 8, "routine", (0, 1, 2)), (9, 13, "unison", (0, 1, 2, 3))]
    # a second group move over the end of the first: the first keeps its start, on its own members
    g2 = _checked(pg.group_with_group_move(g, _routine(6, 11, [1, 2], start=20), chain=CHAIN))
    moves = sorted((s["first"], s["last"], tuple(s["dancers"]), tuple(s["members"]))
                   for s in g2["modes"] if s["mode"] == "routine")
    assert moves == [(3, 5, (0, 1, 2), (100, 200, 300)), (6, 11, (1, 2), (220, 320))], \
        "dancer 0 alone is left no group move on bars 6-8"
    danced = _danced(g2)
    assert danced[1, 7] == 221 and danced[0, 4] == 101 and (0, 7) not in danced


def test_dancers_removed_or_reordered_keep_each_member_with_its_dancer():
    g = _checked(pg.check_group({"modes": [_routine(2, 9, [0, 1, 2])]}, N_DANCERS, N_BARS))
    order = [2, 3, 0, 1]  # the dancer now at k was dancer order[k]
    moved = _checked(pg.group_reordered(g, order))
    new_of = {old: new for new, old in enumerate(order)}
    assert _danced(moved) == {(new_of[d], b): v for (d, b), v in _danced(g).items()}
    less = _checked(pg.group_without_dancer(g, 0), N_DANCERS - 1)
    s, = less["modes"]
    assert (s["dancers"], s["leader"], s["members"]) == ([0, 1], 0, [200, 300])
    pair = pg.check_group({"modes": [_routine(2, 9, [0, 1])]}, N_DANCERS, N_BARS)
    assert _checked(pg.group_without_dancer(pair, 1), N_DANCERS - 1)["modes"] == [], "one member is no group move"


# an edit: a mode on bars and dancers, a group move, or a dancer removed / moved
MODE_EDIT = st.tuples(st.just("mode"), st.integers(0, N_BARS - 1), st.integers(0, N_BARS - 1),
                      st.sets(st.integers(0, N_DANCERS - 1), min_size=1),
                      st.sampled_from(["own", "unison", "mirror", "canon"]))
MOVE_EDIT = st.tuples(st.just("move"), st.integers(0, N_BARS - 1), st.integers(0, 5),
                      st.lists(st.integers(0, N_DANCERS - 1), min_size=2, max_size=N_DANCERS, unique=True),
                      st.integers(0, 20))
DANCER_EDIT = st.tuples(st.just("dancers"), st.permutations(range(N_DANCERS)))


@given(st.lists(st.one_of(MODE_EDIT, MOVE_EDIT, DANCER_EDIT), max_size=8))
def test_any_edits_keep_every_group_move_bar_on_the_move_it_gave(edits):
    g = pg.check_group({}, N_DANCERS, N_BARS)
    given_moves: dict = {}  # (dancer, bar) -> the move the last group move set there gave it
    for edit in edits:
        if edit[0] == "mode":
            _, a, b, dancers, mode = edit
            g = pg.group_with_mode(g, a, b, dancers, mode, chain=CHAIN)
        elif edit[0] == "move":
            _, first, length, dancers, start = edit
            span = _routine(first, min(first + length, N_BARS - 1), dancers, start)
            g = pg.group_with_group_move(g, span, chain=CHAIN)
            given_moves.update({(d, b): v for (d, b), v in _danced({"modes": [span]}).items()})
        else:
            order = list(edit[1])
            g = pg.group_reordered(g, order)
            new_of = {old: new for new, old in enumerate(order)}
            given_moves = {(new_of[d], b): v for (d, b), v in given_moves.items()}
        _checked(g)
        for key, move in _danced(g).items():
            assert move is not None and given_moves[key] == move, f"dancer {key[0]} on bar {key[1]}"


@pytest.fixture(scope="module")
def trio(tmp_path_factory):
    """The generated trio (``engine.demo.routine``) imported as one routine: ``(library, take ids)``."""
    from engine.demo.routine import TRIO_SPOTS, add_routine
    from engine.library.store import Library

    folder = tmp_path_factory.mktemp("trio")
    lib = Library.open(folder / "trio.sqlite")
    takes = add_routine(lib, folder / "generated_routine", spots=TRIO_SPOTS)
    yield lib, takes
    lib.close()


def test_the_trio_s_own_takes_give_the_later_part_its_members(trio):
    """The chain the editor gives: the generated trio's next moves (``engine.group.modes.successor``)."""
    from engine.group.modes import member_bars, successor
    from engine.group.project import spans_from_json
    from engine.group.routine import group_move

    lib, takes = trio
    lead = next(s for s in lib.segments if s.take_id == takes[0] and not s.mirrored and s.index == 1)
    span = group_move(lib, lead.id, 2, 9, dancers=(0, 1, 2))
    g = pg.group_with_group_move(pg.check_group({}, 3, N_BARS), span.to_json())
    chain = lambda s, k: successor(lib, s, k)  # noqa: E731
    cut = pg.check_group(pg.group_with_mode(g, 4, 5, range(3), "mirror", chain=chain), 3, N_BARS)
    whole = {d: member_bars(lib, span, d) for d in span.dancers}
    parts = [s for s in spans_from_json(cut, 3, N_BARS) if s.mode == "routine"]
    assert [(s.first, s.last) for s in parts] == [(2, 3), (6, 9)]
    for part in parts:
        for d in part.dancers:
            assert member_bars(lib, part, d) == {b: whole[d][b] for b in part.bars()}
    assert successor(lib, lead.id, 10_000) is None


def test_two_dancers_leading_each_other_on_other_bars_are_both_followed(trio):
    """Found by the undo property with group moves: a unison led by dancer 2 that dancer 1 is in,
    and one led by dancer 1 that dancer 2 is in (the editor leads a mode by the current dancer),
    and Generate planned dancer 1 before its leader and failed (no plan to copy)."""
    from test_compose import fake_song

    from engine.group import modes as md

    lib, _ = trio
    song = fake_song(n_bars=10, bpm=120.0)
    spans = [md.ModeSpan(1, 2, (1, 0), "unison", leader=1), md.ModeSpan(5, 6, (0, 1, 2), "unison", leader=0),
             md.ModeSpan(3, 4, (0, 1, 2), "routine", leader=0,
                         members=[s.id for s in lib.segments if s.index == 3 and not s.mirrored][:3])]
    order = md.planning_order(3, spans)
    assert order.index(1) < order.index(2), "dancer 3 follows dancer 2 only"
    plans = md.plan_group(lib, song, 3, spans)
    rows = [list(p.assignments) for p in plans]
    assert rows[0][1:3] == rows[1][1:3] and rows[1][5:7] == rows[0][5:7] == rows[2][5:7]
    assert [rows[d][3:5] for d in range(3)] == [list(md.member_bars(lib, spans[2], d).values()) for d in range(3)]


def test_setting_a_group_move_is_not_a_mode_edit():
    with pytest.raises(ValueError):
        pg.group_with_mode(pg.check_group({}, 3, N_BARS), 0, 3, range(3), "routine")
