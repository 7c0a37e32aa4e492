"""The choice model's utility for Good marks on one body part (docs/decisions/037)."""
from __future__ import annotations

import numpy as np

from engine.library.features import PART_POSITIONS
from engine.search import guided, part_choice
from engine.search import similarity as simmod
from engine.search.session import SearchSession
from test_part_marks import arms_legs_library  # noqa: F401  (a fixture)
from test_search import synthetic_library


def test_the_part_displacement_is_the_joints_squared_distance_at_the_best_shift():
    """``d_P`` read off the part's ``Sim`` and lengths equals ``min_s |M t_a − shift_s M t_b|²``
    computed from the joint positions themselves (unscaled, numpy)."""
    lib = synthetic_library(120, seed=5, clusters=3)
    f = lib.features
    m = PART_POSITIONS["upper"]
    pos = f.traj.astype(np.float64).reshape(120, -1, simmod.TRAJ_POSE_DIM) @ m.T  # (N, 9, 3·J)
    longest = float(np.sqrt((pos ** 2).sum(axis=(1, 2)).max()))
    padded = np.zeros((120, simmod.TRAJ_DIM), np.float32)  # every row scaled by one length: no product passes 1
    padded.reshape(120, -1, simmod.TRAJ_POSE_DIM)[:, :, :pos.shape[2]] = pos / longest
    rows = [0, 9, 60, 119]
    best_dot = (simmod._moves_numpy(padded, padded[rows], sigma=1.0, log=True).astype(np.float64) + 1.0) * longest ** 2
    sq = (pos ** 2).sum(axis=(1, 2))
    want = np.maximum(sq[:, None] + sq[rows][None, :] - 2.0 * best_dot, 0.0)
    lengths = simmod.part_lengths(f, "upper")
    np.testing.assert_allclose(lengths ** 2, sq, rtol=1e-4)
    got = part_choice.part_displacement(simmod.similarity_rows(f, rows, "moves", part="upper"), lengths, lengths[rows])
    np.testing.assert_allclose(got, want, atol=2e-4 * float(np.median(want)) + 1e-7)
    assert np.all(got[rows, np.arange(len(rows))] < 1e-5)  # a move against itself


def test_a_part_marks_evidence_is_the_choice_under_the_part_utility(arms_legs_library):  # noqa: F811
    """One Good mark on the upper body adds ``log Σ_page e^u − log e^{u(·, g)}`` with ``u`` the part's
    utility (the joints' distance and the whole body's ``Sim``, weighed by β), not ``β Sim`` on the part."""
    lib, _ = arms_legs_library
    s = SearchSession(lib, 0.5)
    page = list(s.first_page())
    g = page[2]
    s.search(good=[g], parts={g: "upper"})
    f, rows = lib.features, s.rows_of(page)
    lengths = simmod.part_lengths(f, "upper")
    u = part_choice.part_utility(simmod.similarity_rows(f, rows, "moves", part="upper"),
                                 simmod.similarity_rows(f, rows, "moves"), lengths, lengths[rows], s.focus.beta)
    want = guided.choice_evidence(u, u[:, [2]], 1.0)
    np.testing.assert_allclose(s._evidence, want, rtol=1e-5, atol=1e-5)
    old = guided.choice_evidence(simmod.similarity_rows(f, rows, "moves", part="upper"),
                                 simmod.similarity_rows(f, rows[[2]], "moves", part="upper"), s.focus.beta)
    assert np.abs(old - want).max() > 0.1  # the two models differ on this library


def test_a_part_mark_not_on_the_page_folds_with_its_own_whole_body_column(arms_legs_library):  # noqa: F811
    """A Good mark on a part that is not one of the page's moves (a move from the map) still gets its
    comparison: its whole-body column is computed for the utility, and the pages go on."""
    lib, _ = arms_legs_library
    s = SearchSession(lib, 0.5)
    page = set(s.first_page())
    off = next(int(i) for i in lib.ids if int(i) not in page)
    nxt = s.search(good=[off], parts={off: "upper"})
    assert len(nxt) == s.page_size
    assert np.isfinite(s._evidence).all() and s._evidence.max() > 0.0


def test_the_part_utility_is_the_distance_and_the_whole_body_up_to_a_row_constant():
    """``part_utility`` = β (w_W Sim − w_D d_P) less β w_D |M t_a|², which no choice nor rank reads."""
    lib = synthetic_library(80, seed=2, clusters=2)
    f, rows = lib.features, [3, 40, 79]
    lengths = simmod.part_lengths(f, "upper")
    sp, sw = simmod.similarity_rows(f, rows, "moves", part="upper"), simmod.similarity_rows(f, rows, "moves")
    u = part_choice.part_utility(sp, sw, lengths, lengths[rows], 20.0)
    full = 20.0 * (part_choice.WHOLE_BODY_WEIGHT * sw
                   - part_choice.DISPLACEMENT_WEIGHT * part_choice.part_displacement(sp, lengths, lengths[rows]))
    gap = full - u  # the same along each row
    np.testing.assert_allclose(gap, np.repeat(gap[:, :1], len(rows), axis=1), atol=2e-3)
    np.testing.assert_allclose(gap[:, 0], -20.0 * part_choice.DISPLACEMENT_WEIGHT * lengths ** 2, rtol=1e-4, atol=2e-3)
