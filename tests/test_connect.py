"""Connectivity S = S_pose + S_move (SPEC §5.2) and the successor table, on generated arrays."""
from types import SimpleNamespace

import numpy as np
import pytest

from engine.dance import connect


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1), 0.0)


def random_feats(n, L=6, seed=0, zero_vel=False):
    rng = np.random.default_rng(seed)
    feats = SimpleNamespace(
        first_dir=_unit(rng.normal(size=(n, L, 3))),
        last_dir=_unit(rng.normal(size=(n, L, 3))),
        first_vel=rng.normal(size=(n, L, 3)),
        last_vel=rng.normal(size=(n, L, 3)),
        next_row=np.full(n, -1),
        intensity_norm=rng.random(n),
    )
    if zero_vel:
        feats.first_vel[:, 0] = 0.0
        feats.last_vel[:, 1] = 0.0
    return feats


def weights(L=6):
    w = np.arange(1, L + 1, dtype=float)
    return w / w.sum()


def reference_s(feats, a, b, beta):
    """The formula written out link by link, one pair at a time."""
    def h(v):
        n = np.linalg.norm(v)
        return v / n if n > 1e-12 else np.zeros(3)

    s_pose = s_move = 0.0
    for l in range(len(beta)):
        va, vb = feats.last_dir[a, l], feats.first_dir[b, l]
        s_pose += beta[l] * h(va) @ h(vb)
        d = h(vb - va)
        s_move += beta[l] * max(d @ h(feats.last_vel[a, l]), 0) * max(d @ h(feats.first_vel[b, l]), 0)
    return s_pose + s_move


def test_batched_similarity_matches_the_formula_pair_by_pair():
    feats = random_feats(7, zero_vel=True)
    beta = weights()
    s = connect.join_similarity(feats, weights=beta)
    assert s.shape == (7, 7)
    ref = np.array([[reference_s(feats, a, b, beta) for b in range(7)] for a in range(7)])
    np.testing.assert_allclose(s, ref, atol=1e-12)
    assert np.all(np.isfinite(s)) and s.max() <= 2 + 1e-12 and s.min() >= -1 - 1e-12


def test_identical_pose_gives_pose_one_and_no_nan():
    feats = random_feats(3)
    feats.first_dir[1] = feats.last_dir[0]  # join 0 -> 1 between identical poses: d = 0 for every link
    s = connect.join_similarity(feats, [0], [1], weights=weights())
    assert np.isfinite(s[0, 0])
    assert s[0, 0] == pytest.approx(1.0)  # S_pose = Σβ = 1, S_move = 0 (h(0) = 0)


def test_cost_is_inverse_clamped_and_natural_successor_is_best():
    feats = random_feats(6, seed=3)
    feats.next_row[2] = 4
    c = connect.join_cost(feats, weights=weights())
    s = connect.join_similarity(feats, weights=weights())
    assert np.all(np.isinf(np.diag(c)))
    off = ~np.eye(6, dtype=bool)
    off[2, 4] = False
    np.testing.assert_allclose(c[off], 1 / np.maximum(s[off], connect.EPS))
    assert c[2, 4] == connect.NATURAL_COST
    assert c[2, 4] <= c[np.isfinite(c)].min()
    assert np.argmin(c[2]) == 4


def test_successor_table_exact_when_candidates_cover_library():
    feats = random_feats(40, seed=5)
    feats.next_row[:] = np.r_[np.arange(1, 40), -1]
    beta = weights()
    rows, costs = connect.build_successor_table(feats, k=8, weights=beta, candidates=39)
    c = connect.join_cost(feats, weights=beta)
    for a in range(40):
        best = np.sort(c[a])[:8]
        np.testing.assert_allclose(costs[a], best, rtol=1e-4)
        assert a not in rows[a]
        if a < 39:
            assert rows[a, 0] == a + 1  # natural successor first


def test_successor_table_chunked_candidates_keep_natural_successor():
    feats = random_feats(300, seed=6)
    feats.next_row[:] = np.r_[np.arange(1, 300), -1]
    rows, costs = connect.build_successor_table(feats, k=4, weights=weights(), candidates=8, chunk=64)
    assert rows.shape == (300, 4)
    assert np.all(rows[:-1, 0] == np.arange(1, 300))
    assert np.all(np.diff(costs, axis=1) >= 0)
    assert np.all(rows != np.arange(300)[:, None])


def test_pair_cost_matches_the_matrix():
    feats = random_feats(9, seed=8)
    feats.next_row[:] = [1, 2, -1, 4, -1, 6, 7, 8, -1]
    beta = weights()
    a = np.array([0, 1, 3, 5, 8, 2])
    b = np.array([1, 5, 4, 0, 8, 2])
    full = connect.join_cost(feats, weights=beta, allow_self=True)
    np.testing.assert_allclose(connect.pair_cost(feats, a, b, weights=beta), full[a, b], atol=1e-12)


def test_costs_into_and_from_one_segment_match_the_matrix():
    feats = random_feats(12, seed=9)
    feats.next_row[:] = np.r_[np.arange(1, 12), -1]
    beta = weights()
    full = connect.join_cost(feats, weights=beta)
    for r in (0, 5, 11):
        np.testing.assert_allclose(connect.costs_into(feats, r, weights=beta), full[:, r], rtol=1e-5)
        np.testing.assert_allclose(connect.costs_from(feats, r, weights=beta), full[r], rtol=1e-5)


def test_block_candidate_search_is_exact():
    # Blocks are used when there are many more blocks than candidates; they must
    # find exactly the candidates a plain top-m per row finds (block=1).
    feats = random_feats(1500, seed=10)
    a = connect.build_successor_table(feats, k=4, weights=weights(), candidates=8, block=16)
    b = connect.build_successor_table(feats, k=4, weights=weights(), candidates=8, block=1)
    np.testing.assert_array_equal(np.sort(a[0], axis=1), np.sort(b[0], axis=1))
    # the same candidates; their float32 costs to a rounding (the matrix products' blocks differ:
    # with one BLAS thread they differed by 1 unit in the last place, 1.2e-7)
    np.testing.assert_allclose(a[1], b[1], rtol=1e-6)
