"""Crossings the group solver keeps apart (issue 26, record 023): two pairs in each other's way."""
import pytest

from engine.group import bodies as bd
from engine.group import stage as st
from engine.group.solve import solve
from engine.motion.skeleton import rest_motion

from test_group import FPS, grid


def test_a_fix_that_puts_another_pair_in_the_way_is_followed_by_its_fix():
    """Five arms-out dancers (1.7 m across) in two rows 1.5 m apart, reversed and back over 8
    counts: each of five conflicts had a fix that cleared its pair but made another pair overlap,
    and no fix that did neither; they were left (24 overlap frames). A fix is now followed by one
    of the pair it put in the way, and kept when the period's overlap frames come down in all."""
    bb = grid(12)
    n = int(round((bb[-1, 4] + 1) * FPS))
    spots = st.preset("rows", 5, spacing=1.5)
    forms = [st.Formation(0, spots), st.Formation(4, tuple(reversed(spots)), travel_counts=8),
             st.Formation(8, spots, travel_counts=8)]
    out = solve([rest_motion(n, FPS) for _ in range(5)], forms, bb, FPS)
    assert sum(bd.intersection_frames(out.motions).values()) == 0 and out.unsolved == []
    for d in range(5):  # everyone still arrives on its spot
        for k, f in enumerate(out.arrivals[d]):
            s = out.formations[k].spots[d]
            assert out.motions[d].root_pos[f, [0, 2]] == pytest.approx([s.x, s.z], abs=1e-9)
