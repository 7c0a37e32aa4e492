"""The move map's last step (engine/search/map_refine.py): points moved to where more of
their k nearest on the map are their listed nearest moves; each move's gain is the
recounted change, and the map's hits never go down."""
from __future__ import annotations

import numpy as np

from engine.search import map_refine as mr


def _clustered_map(n: int = 240, seed: int = 0):
    """A map of ``n`` points in 12 blobs, and lists whose members are mostly in the
    same blob but not the map's nearest (a t-SNE-like map that keeps groups, not ranks)."""
    rng = np.random.default_rng(seed)
    blob = rng.integers(12, size=n)
    xy = rng.normal(size=(12, 2))[blob] * 6 + rng.normal(size=(n, 2))
    lists = np.empty((n, 10), dtype=np.int64)
    for i in range(n):
        mates = np.flatnonzero((blob == blob[i]) & (np.arange(n) != i))
        lists[i] = rng.choice(mates, 10, replace=len(mates) < 10) if len(mates) >= 10 else \
            np.concatenate([mates, rng.choice(np.setdiff1d(np.arange(n), [i]), 10 - len(mates), replace=False)])
    return xy, lists


def test_each_moves_gain_is_the_recounted_change_of_the_maps_hits(monkeypatch):
    from scipy.spatial import cKDTree

    xy, lists = _clustered_map(seed=1)
    monkeypatch.setattr(mr, "NEAR", len(xy))  # every point a place could affect is weighed
    k = lists.shape[1]
    tree = cKDTree(xy)
    nd, nn = tree.query(xy, k + 2)
    view = mr.MapView(xy, tree, nd[:, 1:], nn[:, 1:], mr.Listed(lists))
    before = mr.map_hits(xy, lists).sum()
    P = np.arange(0, len(xy), 9)
    places = mr._places(xy, lists[P], nd[:, 1:], np.random.default_rng(0))
    gains = mr.move_gains(view, P, places)
    recounted = np.zeros_like(gains)
    for b, p in enumerate(P):
        for c in range(places.shape[1]):
            moved = xy.copy()
            moved[p] = places[b, c]
            recounted[b, c] = mr.map_hits(moved, lists).sum() - before
    assert np.array_equal(gains, recounted)
    assert (gains > 0).any() and (gains < 0).any()  # the check saw moves both ways


def test_refining_raises_the_hits_and_holds_the_points_it_is_told_to():
    xy, lists = _clustered_map(seed=2)
    before = mr.map_hits(xy, lists).mean()
    out = mr.refined_layout(xy, lists, seed=0)
    assert out.shape == xy.shape and np.isfinite(out).all()
    assert mr.map_hits(out, lists).mean() > before + 0.05
    assert np.array_equal(out, mr.refined_layout(xy, lists, seed=0))  # the same map every time
    held = np.arange(len(xy)) % 2 == 0
    part = mr.refined_layout(xy, lists, seed=0, held=held)
    assert np.array_equal(part[held], xy[held])
    assert not np.array_equal(part[~held], xy[~held])
    assert mr.map_hits(part, lists).mean() >= before


def test_a_map_too_small_to_have_k_neighbours_is_left_as_it_is():
    xy = np.random.default_rng(0).random((12, 2))  # 12 points, 10 listed each: no room to gain
    lists = np.array([[j for j in range(12) if j != i][:10] for i in range(12)])
    assert np.array_equal(mr.refined_layout(xy, lists), xy)
