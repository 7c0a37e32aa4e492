"""The group's edits as pure functions (issue 26; no Qt): mode spans set on a range of bars and
dancers never overlap for a dancer, split and join as the painting of bars says; formation
keyframes set, moved, removed and given travel counts; contacts allowed and taken back; a
shorter song cuts the group. Every result is a group ``check_group`` accepts as it is."""
from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from engine import project_group as pg

N_DANCERS, N_BARS = 4, 12


def _empty(n=N_DANCERS, bars=N_BARS) -> dict:
    return pg.check_group({}, n, bars)


def _painted(g: dict) -> dict:
    """(dancer, bar) -> what it dances there: (mode, leader, canon counts, mirrored or not,
    the span's dancers); "own" where no span is."""
    out = {}
    for d in range(N_DANCERS):
        for b in range(N_BARS):
            spans = [s for s in g["modes"] if s["first"] <= b <= s["last"] and d in s["dancers"]]
            assert len(spans) <= 1, f"dancer {d} is in two spans on bar {b}: {spans}"
            s = spans[0] if spans else None
            out[d, b] = "own" if s is None else (s["mode"], s["leader"], s["canon_counts"], d in s["mirrored"],
                                                  tuple(sorted(s["dancers"])))
    return out


EDIT = st.tuples(st.integers(0, N_BARS - 1), st.integers(0, N_BARS - 1),
                 st.sets(st.integers(0, N_DANCERS - 1), min_size=1),
                 st.sampled_from(["own", "unison", "mirror", "canon"]), st.integers(0, N_DANCERS - 1),
                 st.sampled_from([1, 2, 4]))


@given(st.lists(EDIT, max_size=8))
def test_mode_spans_never_overlap_and_paint_the_bars_as_set(edits):
    """Brute force: after each edit every (dancer, bar) of the range dances the new mode (or its
    own, for "own" or a lone dancer), every other one what it danced before, except where the
    span it was in lost its other dancers (then it is alone: its own moves)."""
    g = _empty()
    for first, last, dancers, mode, leader, k in edits:
        before = _painted(g)
        g = pg.group_with_mode(g, first, last, dancers, mode, leader=leader, canon_counts=k)
        assert pg.check_group(g, N_DANCERS, N_BARS) == g
        after = _painted(g)
        lo, hi = sorted((first, last))
        alone = len(dancers) < 2 or mode == "own"
        for (d, b), now in after.items():
            if lo <= b <= hi and d in dancers:
                assert (now == "own") if alone else (now[0] == mode and now[4] == tuple(sorted(dancers))), (d, b, now)
            elif before[d, b] == "own":
                assert now == "own", (d, b, now)
            elif now != before[d, b]:
                # its span lost the dancers set here: the rest of it keeps the mode, or goes when one is left
                was = before[d, b]
                left = tuple(x for x in was[4] if not (lo <= b <= hi and x in dancers))
                assert (now == "own" and len(left) < 2) or (now[0] == was[0] and now[4] == left), (d, b, was, now)
        # joined where nothing tells two spans apart
        for a in g["modes"]:
            for b in g["modes"]:
                assert not (a["last"] + 1 == b["first"] and all(a[k] == b[k] for k in pg._SPAN_KEYS)), g["modes"]


def test_a_span_set_inside_another_cuts_it_in_three_and_each_their_own_joins_it_back():
    g = pg.group_with_mode(_empty(), 0, 11, range(4), "unison", leader=0)
    assert [(s["first"], s["last"]) for s in g["modes"]] == [(0, 11)]
    cut = pg.group_with_mode(g, 4, 7, [2, 3], "canon", leader=3, canon_counts=2)
    spans = [(s["first"], s["last"], s["mode"], s["dancers"]) for s in cut["modes"]]
    assert spans == [(0, 3, "unison", [0, 1, 2, 3]), (4, 7, "unison", [0, 1]), (4, 7, "canon", [3, 2]),
                     (8, 11, "unison", [0, 1, 2, 3])]
    assert cut["modes"][2]["leader"] == 3 and cut["modes"][2]["canon_counts"] == 2  # the leader goes first
    back = pg.group_with_mode(cut, 4, 7, [2, 3], "unison", leader=0)
    # dancers 0 and 1 over bars 4..7 and 2, 3 there are two spans; the whole set again is one
    assert len(back["modes"]) == 4
    whole = pg.group_with_mode(back, 4, 7, range(4), "unison", leader=0)
    assert [(s["first"], s["last"]) for s in whole["modes"]] == [(0, 11)]
    assert pg.group_with_mode(whole, 0, 11, range(4), "own")["modes"] == []


def test_mirror_mirrors_every_other_dancer_from_the_leader_or_the_chosen_ones():
    g = pg.group_with_mode(_empty(), 2, 5, range(4), "mirror", leader=1)
    (s,) = g["modes"]
    assert s["dancers"] == [1, 0, 2, 3] and s["leader"] == 1 and s["mirrored"] == [0, 2]
    chosen = pg.group_with_mode(_empty(), 2, 5, range(4), "mirror", leader=0, mirrored=[3])
    assert chosen["modes"][0]["mirrored"] == [3]
    assert pg.group_with_mode(_empty(), 2, 5, range(4), "unison", mirrored=[3])["modes"][0]["mirrored"] == []
    with pytest.raises(ValueError):
        pg.group_with_mode(_empty(), 0, 1, range(4), "samba")


def test_a_formation_keyframe_is_set_moved_given_counts_and_removed():
    g = _empty(3)
    assert pg.spots_in_force(g, 5) is None
    base = [[-1.5, 0.0, 0.0], [0.0, 0.0, 0.0], [1.5, 0.0, 0.0]]
    g1 = pg.group_with_spot(g, 4, 1, 0.5, -1.0, base)  # no keyframe there: one made from the base
    assert g1["formations"] == [{"bar": 4, "spots": [[-1.5, 0.0, 0.0], [0.5, -1.0, 0.0], [1.5, 0.0, 0.0]],
                                 "travel_counts": None}]
    assert base[1] == [0.0, 0.0, 0.0]  # the base is not changed
    g2 = pg.group_with_formation(g1, 8, [[0.0, 1.0, 90.0], [1.0, 1.0, 0.0], [2.0, 1.0, 0.0]], travel_counts=8)
    g3 = pg.group_with_spot(g2, 8, 0, -2.0, 2.0, base)  # the keyframe's own spots, facing kept
    assert pg.formation_at(g3, 8)["spots"][0] == [-2.0, 2.0, 90.0] and pg.formation_at(g3, 8)["travel_counts"] == 8
    assert pg.spots_in_force(g3, 2) == pg.formation_at(g3, 4)["spots"]  # before the first: the first's
    assert pg.spots_in_force(g3, 6) == pg.formation_at(g3, 4)["spots"]
    assert pg.spots_in_force(g3, 11) == pg.formation_at(g3, 8)["spots"]
    g4 = pg.group_with_formation(g3, 8, pg.formation_at(g3, 8)["spots"], travel_counts=2)
    assert pg.formation_at(g4, 8)["travel_counts"] == 2
    assert [f["bar"] for f in pg.group_without_formation(g4, 4)["formations"]] == [8]
    for h in (g1, g2, g3, g4):
        assert pg.check_group(h, 3, N_BARS) == h
    assert g == _empty(3)  # nothing given was changed


def test_a_contact_is_allowed_once_and_taken_back():
    g = pg.group_with_contact(_empty(), 2, 0)
    assert g["contacts"] == [[0, 2]]
    assert pg.group_with_contact(g, 0, 2)["contacts"] == [[0, 2]]
    assert pg.group_with_contact(pg.group_with_contact(g, 3, 1), 2, 0, allowed=False)["contacts"] == [[1, 3]]
    with pytest.raises(ValueError):
        pg.group_with_contact(g, 1, 1)


def test_a_shorter_song_cuts_the_spans_and_drops_the_keyframes_beyond_it():
    g = pg.group_with_mode(_empty(), 2, 9, range(4), "unison")
    g = pg.group_with_mode(g, 10, 11, [0, 1], "mirror")
    g = pg.group_with_formation(g, 7, [[0.0, 0.0, 0.0]] * 4)
    g = pg.group_with_formation(g, 3, [[1.0, 0.0, 0.0]] * 4)
    cut = pg.group_on_bars(g, 6)
    assert [(s["first"], s["last"]) for s in cut["modes"]] == [(2, 5)]
    assert [f["bar"] for f in cut["formations"]] == [3]
    assert pg.check_group(cut, N_DANCERS, 6) == cut
