"""The stage's edges (issue 26, record 028): the solver keeps every dancer's root on the stage."""
from types import SimpleNamespace

import numpy as np
import pytest

from engine.group import bodies as bd
from engine.group import evaluate as gev
from engine.group import stage as st
from engine.group.solve import solve
from test_group import FPS, grid, standing

STAGE = st.Stage()


def _front_swap(z, n_bars=6):
    """Two standing dancers 1.5 m apart on a line at ``z`` swap places over 8 counts."""
    bb = grid(n_bars)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = tuple(st.Spot(s.x, z) for s in st.preset("line", 2))
    return bb, n, [st.Formation(0, spots), st.Formation(3, tuple(reversed(spots)), travel_counts=8)]


def _furthest_out(motions, margin=0.0, stage=STAGE):
    """Each root's furthest distance past the stage shrunk by ``margin`` (measured here, not by the
    code under test)."""
    half = np.array([stage.width / 2 - margin, stage.depth / 2 - margin])
    return [float(np.linalg.norm(np.maximum(np.abs(m.root_pos[:, [0, 2]]) - half, 0.0), axis=1).max())
            for m in motions]


def test_the_distance_beyond_the_stage_is_zero_on_it_and_euclidean_past_a_corner():
    pts = np.array([[0.0, 0.0], [6.0, 4.0], [6.3, 0.0], [0.0, -4.5], [7.0, 5.0], [5.9, 3.9]])
    assert STAGE.beyond(pts) == pytest.approx([0.0, 0.0, 0.3, 0.5, np.sqrt(2.0), 0.0])
    assert STAGE.beyond(pts, margin=0.25)[[1, 5]] == pytest.approx([np.hypot(0.25, 0.25), np.hypot(0.15, 0.15)])
    assert not STAGE.pushed_out(pts[:1], [[5.75, 3.75]]) and STAGE.pushed_out(pts[:1], pts[5:6])  # the margin's line
    assert not STAGE.pushed_out(pts[2:3], pts[2:3] - [0.1, 0.0])  # a spot already out may come in


@pytest.mark.parametrize("lanes", [True, False])
def test_a_swap_at_the_front_edge_is_bent_upstage_not_into_the_audience(lanes):
    """On a line 0.2 m from the front edge, two dancers swapping places were curved apart with one
    bulge towards the audience: the lanes put dancer 2's root 0.5 m past the front edge, the body
    solver alone 0.2 m. A bend that leaves the stage is now refused, and a path bent upstage is
    kept: both still clear, no root past the edge, none further out than its spots (0.05 m inside
    the margin's line)."""
    bb, n, forms = _front_swap(3.8)
    out = solve([standing(n), standing(n)], forms, bb, FPS, lanes=lanes)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    assert [a.kind for a in out.actions] == ["curve"]
    assert _furthest_out(out.motions) == [0.0, 0.0]
    assert max(_furthest_out(out.motions, 0.25)) == pytest.approx(0.05)
    assert all(m.root_pos[:, 2].max() <= 3.8 + 1e-9 for m in out.motions)


@pytest.mark.parametrize("lanes", [True, False])
def test_a_pair_only_a_bend_off_the_stage_would_clear_is_kept_apart_past_the_edge_and_said(lanes):
    """On a stage 1 m deep, two dancers swapping along it can be kept apart only by a bend of 0.4 m
    or more, which takes a root past the edge. An overlap is the worse fault: the same fixes are
    tried with the edges let go, the pair is kept apart, and the fix is marked ``off_stage`` (its
    text says so, and evaluate says how far), so the creator sees it. (Before record 028, the lanes
    bent one 0.7 m and the body solver 0.4 m past the edge and said nothing; with 028 alone the pair
    was left overlapping.)"""
    bb, n, forms = _front_swap(0.0)
    narrow = st.Stage(width=12.0, depth=1.0)
    out = solve([standing(n), standing(n)], forms, bb, FPS, stage=narrow, lanes=lanes)
    assert bd.intersection_frames(out.motions) == {(0, 1): 0} and out.unsolved == []
    off = [a for a in out.actions if a.params.get("off_stage")]
    assert off and all(len(a.pair) == 2 for a in off) and "past the stage's edge" in off[0].text
    assert max(_furthest_out(out.motions, 0.25, narrow)) > 0.0  # past the margin's line, as it had to be
    # on the usual stage the same swap needs no such fix
    wide = solve([standing(n), standing(n)], forms, bb, FPS, lanes=lanes)
    assert not any(a.params.get("off_stage") for a in wide.actions) and _furthest_out(wide.motions) == [0.0, 0.0]


def test_evaluate_reports_how_far_each_root_went_past_the_edge():
    n = 30
    inside, out_front, out_side = standing(n, x=5.0, z=3.9), standing(n, z=3.0), standing(n, x=-2.0)
    out_front.root_pos[:, 2] += np.linspace(0.0, 1.4, n)  # walks to 0.4 m past the front edge
    out_side.root_pos[:, 0] -= np.linspace(0.0, 4.25, n)  # to 0.25 m past the left edge
    group = SimpleNamespace(motions=[inside, out_front, out_side])
    assert gev.beyond_stage(group) == pytest.approx([0.0, 0.4, 0.25])
    assert gev.beyond_stage(group, st.Stage(width=20.0, depth=20.0)) == [0.0, 0.0, 0.0]


def test_a_dance_that_walks_off_the_stage_is_held_nearer_its_spot():
    """A dancer 1 m from the right edge whose dance walks 1.5 m to the right: placed on its spot,
    its root went 0.5 m past the edge. It is now tethered before any pair is met, with the least
    share of its own travel taken out that keeps it inside the margin's line; its partner, whose
    dance stands, is left alone."""
    bb = grid(4)
    n = int(round((bb[-1, 4] + 1) * FPS))
    walker = standing(n)
    walker.root_pos[:, 0] += np.linspace(0.0, 1.5, n)
    forms = [st.Formation(0, (st.Spot(-5.0, 0.0), st.Spot(5.0, 0.0)))]
    out = solve([standing(n), walker], forms, bb, FPS)
    assert _furthest_out(out.motions, 0.25) == pytest.approx([0.0, 0.0], abs=1e-3)
    assert [(a.kind, a.pair, a.params["share"]) for a in out.actions] == [("tether", (1,), 0.5)]
    assert out.actions[0].params["past_edge_m"] == 0.5 and "dancer 2's own travel took it 0.50 m past" in \
        out.actions[0].text and out.actions[0].to_json()["dancers"] == [1]
    assert out.motions[1].root_pos[-1, 0] == pytest.approx(5.75)  # half its walk taken out
    assert np.abs(out.motions[0].root_pos[:, 0] + 5.0).max() < 1e-9
