"""Crossings the group solver keeps apart (issue 26, record 023): two pairs in each other's way."""
import numpy as np
import pytest

from engine.group import bodies as bd
from engine.group import stage as st
from engine.group.solve import solve
from engine.motion.skeleton import CANONICAL, rest_motion
from test_group import FPS, grid, rows_reversed_and_back, standing


def test_a_fix_that_puts_another_pair_in_the_way_is_followed_by_its_fix():
    """Five arms-out dancers (1.7 m across) in two rows 1.5 m apart, reversed and back over 8
    counts: each of five conflicts had a fix that cleared its pair but made another pair overlap,
    and no fix that did neither; they were left (24 overlap frames). A fix is now followed by one
    of the pair it put in the way, and kept when the period's overlap frames come down in all."""
    out = rows_reversed_and_back(5, 1.5)
    assert any(a.frames_before > 0 and "lane_m" not in a.params for a in out.actions)


def test_a_pair_no_one_fix_clears_even_alone_is_fixed_in_two_steps():
    """One dancer crosses 4 m through the spot of another, whose own dance steps 1.6 m towards the
    crosser's new spot late in the travel (as the middle dancer of Let's Go Fishin's diagonal,
    canon:2, did). A bend clears the pass but not the arrival, a wider spacing or a tether the
    arrival but not the pass, and a stagger would make the crosser sprint: no one fix cleared the
    pair even alone, and 18 overlap frames were left. The trial that leaves the period fewest
    overlap frames is now kept, and the pair met again from there. Lanes are left out: the body
    solver's rule."""
    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    forms = [st.Formation(0, (st.Spot(-2.0, 0.0), st.Spot(0.0, 0.0))),
             st.Formation(3, (st.Spot(2.0, 0.0), st.Spot(0.0, 0.0)), travel_counts=8)]
    w0, w1 = st.travels(forms, bb)[0].window
    u = (np.arange(n) / FPS - w0) / (w1 - w0)
    stepping = standing(n)
    stepping.root_pos[:, 0] += 1.6 * np.sin(np.pi * np.clip((u - 0.84) / 0.16, 0, 1)) ** 2  # out at 92 %, back
    motions = [standing(n), stepping]
    out = solve(motions, forms, bb, FPS, lanes=False)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    fixes = [a for a in out.actions if a.pair == (0, 1)]
    assert len(fixes) == 2 and fixes[0].frames_before > fixes[1].frames_before > 0
    assert fixes[0].params["frames_left"] == fixes[1].frames_before and "left there" in fixes[0].text


def test_an_overlap_as_a_travel_starts_is_met_in_the_period_before():
    """Two dancers 0.9 m apart on their spots, moving 1 m to the right together over 8 counts; one
    swings its arms out to the sides in the travel's first 6 frames and reaches the other. A
    staggered start, a bend or a wider spacing at the travel's end cannot move anyone in its first
    frames (the paths leave the spots slowly), and there is no own travel to tether: the 6 frames
    were left, red, ``no_fix`` (as dancers 1 and 2 of Let's Go Fishin', 6 in a line, unison, at bar
    79, where the one tethered off the edge was caught up by its neighbour). An overlap that starts
    where the period before is checked too is now met in that period: the spots there spread."""
    bb = grid(6)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = (st.Spot(0.0, 0.0), st.Spot(0.9, 0.0))
    forms = [st.Formation(0, spots), st.Formation(3, tuple(st.Spot(s.x + 1.0, s.z) for s in spots), travel_counts=8)]
    first = int(np.ceil(st.travels(forms, bb)[0].window[0] * FPS))
    reaching = standing(n)
    for side in ("Left", "Right"):
        reaching.local_rot[first + 1:first + 7, CANONICAL.index(f"{side}Arm")] = [0.0, 0.0, 0.0, 1.0]
    out = solve([reaching, standing(n)], forms, bb, FPS)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    (fix,) = [a for a in out.actions if a.pair == (0, 1)]
    assert fix.kind == "widen" and fix.keyframe == 0 and fix.frames_before == 6
    assert out.formations[0].spots != spots and out.formations[1].spots == forms[1].spots


def test_a_chain_may_start_from_any_fix_that_clears_the_pair_alone():
    """Six arms-out dancers on a diagonal 1.8 m apart, reversed and back over 8 counts: at the
    second crossing (bar 8) dancers 1 and 5 graze in one frame, mid-crossing, everyone bent about
    everyone. The first six bends that clear them each push one of them into a neighbour no fix
    can then move (the chain tried those only: `CHAIN_TRIES`), and the pair was left, `no_fix`,
    as Let's Go Fishin' at 25 and 50 fps and cgspeed's tech-rave were (record 041). The tenth, a
    1 m bend of dancer 5 alone, is followed by fixes of the two pairs it puts in the way."""
    bb = grid(12)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = st.preset("diagonal", 6, spacing=1.8)
    forms = [st.Formation(0, spots), st.Formation(4, tuple(reversed(spots)), travel_counts=8),
             st.Formation(8, spots, travel_counts=8)]
    out = solve([rest_motion(n, FPS) for _ in range(6)], forms, bb, FPS)
    assert sum(bd.intersection_frames(out.motions).values()) == 0 and out.unsolved == []
    chained = [a for a in out.actions if a.bar == 7]
    assert len(chained) == 3 and chained[0].pair == (0, 4) and chained[0].frames_before == 1
    assert all(4 in a.pair for a in chained[1:])  # the pairs the bend put in the way, fixed in turn


def test_a_pair_in_a_line_too_wide_to_spread_is_parted_with_the_dancers_beyond():
    """Six in a line, 1.6 m apart but the middle two, 0.8 m apart, on a stage with room for 0.6 m
    more but not for the line spread 1.25×; mid-hold everyone holds the arms out and the middle two
    reach each other. Moving those two alone far enough apart brings each as much nearer the next
    dancer, whom they then reach (as `bandai_namco`'s line mirror on Let's Go Fishin' squeezed its
    neighbours at bar 9): 20 frames were left, `stage_too_small`. The line is now opened between
    them: every spot beyond each of the two moves with it, so no two spots come nearer."""
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    xs = (-3.6, -2.0, -0.4, 0.4, 2.0, 3.6)
    forms = [st.Formation(0, tuple(st.Spot(x, 0.0) for x in xs))]
    motions = [standing(n) for _ in xs]
    for m in motions:
        for side in ("Left", "Right"):
            m.local_rot[40:60, CANONICAL.index(f"{side}Arm")] = [0.0, 0.0, 0.0, 1.0]
    out = solve(motions, forms, bb, FPS, stage=st.Stage(width=8.9, depth=4.0))
    assert sum(bd.intersection_frames(out.motions).values()) == 0 and out.unsolved == []
    (fix,) = out.actions
    assert fix.kind == "widen" and fix.params.get("parted") and "opened" in fix.text and "beyond each moved" in fix.text
    assert not fix.params.get("off_stage")
    gaps = np.diff([s.x for s in out.formations[0].spots])
    assert gaps[2] == pytest.approx(0.8 + fix.params["apart_m"]) and gaps[[0, 1, 3, 4]] == pytest.approx(1.6)
