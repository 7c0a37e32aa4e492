"""The move map: every segment of a library as a point on a plane, moves that
the "moves" ``Sim`` finds alike near each other (issue 25, the editor's Move Map).

**Layout.** t-SNE (van der Maaten and Hinton 2008) with *uniform* affinities on
each segment's ``LAYOUT_NEIGHBOURS`` (10) nearest moves under ``Sim``
(:func:`engine.search.map_neighbours.sim_neighbours`; :func:`uniform_affinities`:
``p_j|i = 1/10`` on the list, symmetrised), started from the signatures' first two
principal axes (so the same library gives the same map, and a map made again from
an old one's positions moves little); then each point moved to where more of its
10 nearest points on the map are its 10 listed moves
(:func:`engine.search.map_refine.refined_layout`: t-SNE keeps a move's group
near it, not its 10 nearest; docs/decisions/031). The optimisation is openTSNE's (Barnes–Hut
below 10,000 points, FFT-interpolated gradients above, one thread); without
openTSNE installed, scikit-learn's Barnes–Hut t-SNE on 60 neighbours, distance
``−log Sim = (1 − c)/σ``, perplexity 19 (scikit-learn comes with librosa; slower).
Layout at 100,000 segments: 0.65 GB of peak memory; 85–175 s of CPU for the
t-SNE, 150 s for the lists and 158 s for the last step (``bench/bench_move_map.py``,
docs/decisions/024 and 031; once per library revision, on a worker: stored).

*The last step* (docs/decisions/031; tuned on the shared library and 20,000 seed 1,
judged on 20,000 seed 2 and 100,000): the agreement of the t-SNE alone and with the
step, shared 0.474 → 0.521, 20,000 seed 1 0.620 → 0.676, seed 2 0.625 → 0.685,
100,000 0.428 → 0.515. Aimed at the exact 10 nearest of every shared segment
instead of the found lists, the step reaches 0.523: the plane can keep more than the
t-SNE variants below did.

*Why these t-SNE settings* (``bench/bench_move_map.py``; the share of each point's 10
nearest points on the map that are among its 10 nearest moves under ``Sim``, 300
rows; chosen on the shared library and a 20,000-segment varied library, judged on
another seed's 20,000 and on 100,000; docs/decisions/024): the 10-neighbour uniform
affinities against the earlier 60 neighbours at perplexity 19: shared library
(376 segments) 0.47 against 0.43; 20,000 0.61 against 0.57, and 0.62 on another
seed's 20,000; 100,000 0.41 against 0.39 with the lists joined forward only
(0.82 of the exact 10 nearest there), 0.43 with the reverse lists too (0.97;
:mod:`engine.search.map_neighbours`); a random layout 0.025, 0.002, 0.000. Tried
and dropped (shared library, every row; 20,000): 5–20 uniform neighbours
(0.44–0.46), perplexity 3–30 on 10–90 neighbours (0.38–0.43), degrees of freedom
0.3–0.8 (0.47–0.48; 0.41 at 20,000), late exaggeration 0.3–2 (0.23–0.42), early
exaggeration 4–24 for 100–500 iterations (0.47–0.48), learning rates N/2–N/20
(0.48), 1,000–2,000 iterations (0.47–0.48), spectral and random starts
(0.47–0.49), rank-weighted and two-scale affinities (0.43–0.46), exact gradients
(0.46), local scaling against hubs (0.45), the misses' affinities raised after a
first layout (0.30–0.44), a precision-weighted (NeRV) refinement (0.48–0.49), a
refinement pulling each row's listed moves inside its 10th map neighbour (it
only lowered the agreement). The shared library stays below 0.5: its near moves
are nearly equally near (the median ``Sim`` of the 10th and 11th nearest differ
by 0.002), and even a 3-D t-SNE keeps only 0.52. UMAP (umap-learn, same lists)
0.35 on the shared library and at 20,000, and a numba compile of tens of seconds
on its first use; the first two principal axes 0.13, 0.02, 0.01.

**New takes** (:func:`update_map`; docs/decisions/039 and 045): the stored
neighbour lists are grown with the new moves, each new segment is placed beside
the weighted medoid of its listed moves already on the map
(:func:`engine.search.map_update.placed_from_lists`), and the last step is run on
the new points and the old points whose lists changed, an old point within
``OLD_REACH`` (5 %) of the map's size of where it was; every other old point stays
exactly where it was (:mod:`engine.search.map_update`). The shared library's last
5 % / 20 % of takes added: the new takes keep 0.408 / 0.444 of their neighbours
(openTSNE's transform placing, then the same step: 0.404 / 0.456; laid out whole
0.483 / 0.528), the whole map 0.516 / 0.502; 6 % / 12 % of the old points move, a
median 0.02 of the map's size. A map stored without lists (before record 039) is
updated by placement only, as before: at the median of its ``PLACE_NEIGHBOURS``
nearest old moves and moved by the t-SNE gradient with the old points held
(openTSNE's ``transform``; :func:`place_new`; without openTSNE the weighted mean of
its ``MAP_NEIGHBOURS`` nearest old moves, relaxed against its new neighbours).
When more than ``RELAYOUT_SHARE`` (half) of the library is new, the whole map
is laid out again, started from the old positions and the new ones so placed
(``MoveMap.relaid``): the old points then move a median 0.039 of the map's size
(after the best similarity transform), the agreement 0.524 (record 031). An
update of 45 % new segments (the shared library, record 045) keeps 0.475 of the
whole map's neighbours, under 0.5; 14 % (a fifth of its takes) keeps 0.502.

**Stored with the library** (:func:`store_map`, ``Library.store_arrays``, one
transaction, names ``move_map_*``, key ``"latest"``, ``MAP_FORMAT`` 2): the
segment ids, their positions, the library revision they were made for, and each
point's 10 nearest moves (map rows, ``int32``) with their ``Sim`` and the
revision they were found for (4 + 4 MB at 100,000 segments). Format 1 (no
lists) is read as a map without lists; lists stored for another revision (an
older program stored the map again without them) are not read.
:func:`move_map` returns the stored map when the revision is the library's,
else updates it and stores the result.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from engine.progress import NULL, Progress
from engine.search.map_neighbours import MAP_NEIGHBOURS, projected_signatures, sim_neighbours
from engine.search.map_refine import refined_layout
from engine.search.map_update import list_weights, refined_update

log = logging.getLogger(__name__)

LAYOUT_NEIGHBOURS = MAP_NEIGHBOURS  # openTSNE: uniform affinities on each segment's 10 nearest moves
FALLBACK_NEIGHBOURS, PERPLEXITY = 60, 19.0  # scikit-learn's t-SNE: perplexity-based (3 × perplexity + 1 neighbours)
EARLY_ITERATIONS, ITERATIONS = 250, 500  # exaggerated, then free
EXAGGERATION = 12.0
RELAYOUT_SHARE = 0.5  # new segments beyond this share of the library: the map is laid out again
RELAX_ROUNDS = 10  # without openTSNE: relaxation rounds of new points among themselves (old points held)
PLACE_NEIGHBOURS, PLACE_PERPLEXITY, PLACE_ITERATIONS = 25, 5.0, 250  # openTSNE's transform defaults
STORE_KEY = "latest"
MAP_FORMAT = 2  # the stored map's arrays: 1 ids, positions, revision, placed; 2 with the lists (record 039)


@dataclass(frozen=True, eq=False)
class MoveMap:
    """A library's move map: ``ids (N,) int64`` segment ids in library row order,
    ``xy (N, 2) float32`` their positions (the unit is the layout's own),
    ``revision`` the library revision it was made for, ``placed`` how many of
    the points were placed against an older layout since it was last laid out
    whole, ``relaid`` whether this update laid it out whole again; ``lists (N, k)
    int32`` each point's ``k`` nearest moves (map rows, nearest first) and
    ``list_sims (N, k) float32`` their ``Sim``, what the last step and the next
    update read (None: a map stored before they were kept, or too small)."""
    ids: np.ndarray
    xy: np.ndarray
    revision: str
    placed: int = 0
    relaid: bool = False
    lists: np.ndarray | None = None
    list_sims: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.ids)

    def rows_near(self, point, count: int) -> np.ndarray:
        """The ``count`` rows nearest ``point (x, y)`` on the map, nearest first."""
        d = ((self.xy - np.asarray(point, dtype=np.float32)) ** 2).sum(axis=1)
        count = min(int(count), len(d))
        if count <= 0:
            return np.zeros(0, dtype=np.int64)
        near = np.argpartition(d, count - 1)[:count]
        return near[np.lexsort((near, d[near]))]

    def rows_in(self, polygon) -> np.ndarray:
        """The rows inside ``polygon (V, 2)`` (a lasso; even–odd rule), ascending."""
        poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
        if len(poly) < 3:
            return np.zeros(0, dtype=np.int64)
        x, y = self.xy[:, 0].astype(np.float64), self.xy[:, 1].astype(np.float64)
        inside = np.zeros(len(x), dtype=bool)
        x0, y0 = poly[:, 0], poly[:, 1]
        x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        box = np.flatnonzero((x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]))
        bx, by = x[box], y[box]
        for ax, ay, bx1, by1 in zip(x0, y0, x1, y1):  # one edge at a time over the points in the box
            cross = (ay > by) != (by1 > by)
            with np.errstate(divide="ignore", invalid="ignore"):
                at = ax + (by - ay) * (bx1 - ax) / (by1 - ay)
            inside[box[cross & (bx < at)]] ^= True
        return np.flatnonzero(inside)


# ---------------------------------------------------------------- layout
def lay_out(feats, *, init=None, seed: int = 0, progress: Progress | None = None) -> np.ndarray:
    """Every row of ``feats`` (anything with ``traj (N, 432)``) on the plane: ``(N, 2) float32``
    (see the module docstring). ``init (N, 2)``: start from these positions
    (a map made again), else from the signatures' first two principal axes."""
    return laid_out(feats, init=init, seed=seed, progress=progress)[0]


def laid_out(feats, *, init=None, seed: int = 0, progress: Progress | None = None):
    """``(xy (N, 2) float32, lists (N, k) int64, sims (N, k) float32)``: :func:`lay_out`'s
    map with the ``MAP_NEIGHBOURS`` nearest moves it was made from (None, None below 4 rows)."""
    progress = progress or NULL
    N = len(feats.traj)
    if N < 4:  # too few for t-SNE: a row of points
        return np.stack([np.arange(N, dtype=np.float32), np.zeros(N, dtype=np.float32)], axis=1), None, None
    try:
        import openTSNE  # noqa: F401
    except ImportError:
        openTSNE = None
    k = LAYOUT_NEIGHBOURS if openTSNE is not None else FALLBACK_NEIGHBOURS
    idx, sim = sim_neighbours(feats, min(k, N - 1), progress=progress.sub(0.0, 0.4))
    # Made again from an old map: no exaggerated phase, which would shuffle the old clusters
    # (half the shared library's takes new: old points moved by a median 0.09 of the map's
    # size without it, 0.19 with it, the agreement 0.43 both ways).
    early = EARLY_ITERATIONS if init is None else 0
    if init is None:
        init = projected_signatures(feats.traj, 2)[0].astype(np.float64)
    start = np.asarray(init, dtype=np.float64)
    start = start - start.mean(axis=0)
    scale = start[:, 0].std()
    start = start / (scale if scale > 0 else 1.0) * 1e-4  # t-SNE's usual start: tiny, the shape kept
    progress.check()
    if openTSNE is None:
        dist = -np.log(np.maximum(sim.astype(np.float64), 1e-12))
        xy = _sklearn_tsne(idx, dist, min(PERPLEXITY, (idx.shape[1] - 1) / 3.0), start, seed, early)
    else:
        xy = _open_tsne(idx, start, seed, early, progress.sub(0.4, 0.8))
    lists, sims = idx[:, :MAP_NEIGHBOURS], sim[:, :MAP_NEIGHBOURS]
    xy = refined_layout(xy, lists, seed=seed, progress=progress.sub(0.8, 1.0))
    progress.update(1.0)
    return np.ascontiguousarray(xy, dtype=np.float32), lists, sims


def uniform_affinities(idx):
    """t-SNE's joint affinities ``P (N, N)`` sparse from neighbour lists ``idx (N, k)``:
    ``p_j|i = 1/k`` for each of ``i``'s ``k`` nearest moves, ``P = (p_j|i + p_i|j) / 2N``."""
    import scipy.sparse as sp

    n, k = idx.shape
    P = sp.csr_matrix((np.full(n * k, 1.0 / k), (np.repeat(np.arange(n), k), idx.ravel())), shape=(n, n))
    P = P + P.T
    return P / P.sum()


def _open_tsne(idx, start, seed, early, progress) -> np.ndarray:
    from openTSNE import TSNEEmbedding
    from openTSNE.affinity import PrecomputedAffinities

    emb = TSNEEmbedding(start, PrecomputedAffinities(uniform_affinities(idx)), random_state=seed, n_jobs=1,
                        verbose=False)
    # In chunks, to report and to cancel between them (the optimiser keeps its
    # state across calls; openTSNE's callbacks would compute the KL divergence).
    done, total = 0, early + ITERATIONS
    for n, params in ((early, dict(exaggeration=EXAGGERATION, momentum=0.5)),
                      (ITERATIONS, dict(momentum=0.8))):
        for a in range(0, n, 50):
            progress.check()
            emb.optimize(min(50, n - a), inplace=True, **params)
            done += min(50, n - a)
            progress.update(done / total)
    return np.asarray(emb)


def _sklearn_tsne(idx, dist, perplexity, start, seed, early) -> np.ndarray:
    import scipy.sparse as sp
    from sklearn.manifold import TSNE

    n, k = idx.shape
    D = sp.csr_matrix((dist.ravel() + 1e-9, idx.ravel(), np.arange(0, n * k + 1, k)), shape=(n, n))
    tsne = TSNE(2, perplexity=min(perplexity, (k - 2) / 3.0), metric="precomputed", init=start.astype(np.float32),
                random_state=seed, early_exaggeration=EXAGGERATION if early else 1.0,
                max_iter=EARLY_ITERATIONS + ITERATIONS)
    return tsne.fit_transform(D)


def place_new(feats, xy_old, old_rows, new_rows, *, progress: Progress | None = None) -> np.ndarray:
    """Positions ``(len(new_rows), 2) float32`` for ``new_rows`` on a map where
    ``old_rows`` sit at ``xy_old``, which stay put (see the module docstring)."""
    old_rows = np.asarray(old_rows, dtype=np.int64)
    new_rows = np.asarray(new_rows, dtype=np.int64)
    xy_old = np.asarray(xy_old, dtype=np.float64)
    if not len(new_rows):
        return np.zeros((0, 2), dtype=np.float32)
    if not len(old_rows):
        raise ValueError("place_new needs points already on the map")
    progress = progress or NULL
    at = np.full(len(feats.traj), -1, dtype=np.int64)
    at[old_rows] = np.arange(len(old_rows))
    try:
        import openTSNE  # noqa: F401
    except ImportError:
        return _relaxed_means(feats, xy_old, old_rows, new_rows, at, progress)
    nb, sim = sim_neighbours(feats, PLACE_NEIGHBOURS, rows=new_rows, among=old_rows, progress=progress)
    return _open_tsne_place(at[nb], sim, xy_old)


def _open_tsne_place(nb, sim, xy_old) -> np.ndarray:
    """openTSNE's way of adding points (its ``transform``): started at the median
    of their nearest old points, moved by the t-SNE gradient with the old points held."""
    import scipy.sparse as sp
    from openTSNE import PartialTSNEEmbedding, TSNEEmbedding
    from openTSNE.affinity import PrecomputedAffinities, joint_probabilities_nn

    dist = -np.log(np.maximum(sim.astype(np.float64), 1e-12))
    P = joint_probabilities_nn(nb, dist, [PLACE_PERPLEXITY], symmetrize=False, normalization="point-wise",
                               n_reference_samples=len(xy_old))
    ref = TSNEEmbedding(np.array(xy_old, dtype=np.float64), PrecomputedAffinities(sp.eye(len(xy_old), format="csr")),
                        n_jobs=1, verbose=False)
    centre = (ref.max(axis=0) + ref.min(axis=0)) / 2  # openTSNE's grid wants the map centred
    ref -= centre
    init = np.median(np.asarray(ref)[nb[:, :MAP_NEIGHBOURS]], axis=1)
    emb = PartialTSNEEmbedding(init, ref, P, **ref.gradient_descent_params)
    emb.optimize(n_iter=PLACE_ITERATIONS, learning_rate=0.1, exaggeration=1.5, momentum=0.8, inplace=True,
                 max_grad_norm=0.25)
    return (np.asarray(emb) + centre).astype(np.float32)


def _relaxed_means(feats, xy_old, old_rows, new_rows, at, progress) -> np.ndarray:
    """Without openTSNE: each new point at the weighted mean of its nearest old
    points, then relaxed against its new neighbours too (old points held), so
    that new moves like each other end near each other."""
    nb, sim = sim_neighbours(feats, MAP_NEIGHBOURS, rows=new_rows, among=old_rows, progress=progress.sub(0, 0.5))
    xy = _weighted_mean(xy_old[at[nb]], sim)
    everything = np.concatenate([old_rows, new_rows])
    nb2, sim2 = sim_neighbours(feats, MAP_NEIGHBOURS, rows=new_rows, among=everything, progress=progress.sub(0.5, 1))
    where = np.full(len(feats.traj), -1, dtype=np.int64)
    where[new_rows] = np.arange(len(new_rows))
    is_new = where[nb2] >= 0
    for _ in range(RELAX_ROUNDS):
        pos = np.where(is_new[..., None], xy[np.maximum(where[nb2], 0)], xy_old[np.maximum(at[nb2], 0)])
        xy = _weighted_mean(pos, sim2)
    return xy.astype(np.float32)


def _weighted_mean(pos, sim) -> np.ndarray:
    """``pos (n, k, 2)`` averaged with weights ``exp(−(d − d₁)/h)`` per row (:func:`list_weights`)."""
    w = list_weights(np.zeros(sim.shape, dtype=np.int64), sim)
    return (pos * w[..., None]).sum(axis=1) / w.sum(axis=1, keepdims=True)


def update_map(feats, ids, old: MoveMap | None, revision: str, *, seed: int = 0,
               progress: Progress | None = None) -> MoveMap:
    """The map of a library whose rows are ``ids`` (``feats`` aligned with them),
    from ``old`` (None: laid out whole): new points placed, then refined with the
    old points whose lists they enter (:mod:`engine.search.map_update`; the other
    old points stay exactly where they were; an ``old`` map without lists: placed
    only, every old point held), points of segments gone dropped; laid out whole
    when more than ``RELAYOUT_SHARE`` is new."""
    progress = progress or NULL
    ids = np.asarray(ids, dtype=np.int64)
    N = len(ids)
    if old is not None and len(old):
        pos = dict(zip(old.ids.tolist(), range(len(old.ids))))
        at = np.array([pos.get(int(i), -1) for i in ids], dtype=np.int64)
        kept = np.flatnonzero(at >= 0)
        new = np.flatnonzero(at < 0)
        if len(kept) >= 4 and len(new) <= RELAYOUT_SHARE * N:
            xy = np.zeros((N, 2), dtype=np.float32)
            xy[kept] = old.xy[at[kept]]
            placed = int(old.placed + len(new))
            if old.lists is None:  # stored before the lists were (docs/decisions/031): placed only
                xy[new] = place_new(feats, old.xy[at[kept]], kept, new, progress=progress)
                return MoveMap(ids, xy, revision, placed=placed)
            # placed from the grown lists, not by openTSNE's transform (docs/decisions/045)
            xy, lists, sims, _ = refined_update(feats, xy, at, old.lists, old.list_sims, seed=seed, progress=progress)
            return MoveMap(ids, xy, revision, placed=placed, lists=lists, list_sims=sims)
        if len(kept) >= 4:  # laid out again, from where the old points were
            init = np.empty((N, 2), dtype=np.float64)
            init[kept] = old.xy[at[kept]]
            init[new] = place_new(feats, old.xy[at[kept]], kept, new)
            xy, lists, sims = laid_out(feats, init=init, seed=seed, progress=progress)
            return MoveMap(ids, xy, revision, relaid=True, lists=lists, list_sims=sims)
    xy, lists, sims = laid_out(feats, seed=seed, progress=progress)
    return MoveMap(ids, xy, revision, relaid=old is not None, lists=lists, list_sims=sims)


# ---------------------------------------------------------------- stored with the library
def _text(a) -> str:
    return bytes(a.astype(np.uint8)).decode("utf-8")


def stored_map(library) -> MoveMap | None:
    """The map last stored with ``library`` (any revision), or None; its lists only
    when they were stored for the same revision and rows (``MAP_FORMAT`` 2)."""
    ids = library.load_array("move_map_ids", STORE_KEY)
    xy = library.load_array("move_map_xy", STORE_KEY)
    rev = library.load_array("move_map_revision", STORE_KEY)
    placed = library.load_array("move_map_placed", STORE_KEY)
    if ids is None or xy is None or rev is None or xy.shape != (len(ids), 2):
        return None
    m = MoveMap(ids.astype(np.int64), xy.astype(np.float32), _text(rev),
                placed=int(placed[0]) if placed is not None and len(placed) else 0)
    fmt = library.load_array("move_map_format", STORE_KEY)
    if fmt is None or int(fmt[0]) != MAP_FORMAT:  # format 1 (no lists), or a newer program's lists
        return m
    lists = library.load_array("move_map_lists", STORE_KEY)
    sims = library.load_array("move_map_list_sims", STORE_KEY)
    made_for = library.load_array("move_map_lists_revision", STORE_KEY)
    shape = (len(ids), MAP_NEIGHBOURS)
    if (lists is None or sims is None or made_for is None or _text(made_for) != m.revision
            or lists.shape != shape or sims.shape != shape or lists.min(initial=0) < 0
            or lists.max(initial=0) >= len(ids)):
        return m  # an older program stored the map again without them, say: they are another map's
    return replace(m, lists=lists.astype(np.int64), list_sims=sims.astype(np.float32))


def store_map(library, m: MoveMap) -> None:
    """Keep ``m`` with ``library`` (every array in one transaction; ``MAP_FORMAT``)."""
    has = m.lists is not None and m.lists.shape[1:] == (MAP_NEIGHBOURS,)
    revision = np.frombuffer(m.revision.encode("utf-8"), np.uint8)
    library.store_arrays(STORE_KEY, {
        "move_map_format": np.array([MAP_FORMAT], dtype=np.int64),
        "move_map_ids": m.ids, "move_map_xy": m.xy, "move_map_placed": np.array([m.placed], dtype=np.int64),
        "move_map_revision": revision,
        # map rows fit in int32: the lists at 100,000 segments are 4 MB, their Sim 4 MB
        "move_map_lists": m.lists.astype(np.int32) if has else np.zeros((0, MAP_NEIGHBOURS), np.int32),
        "move_map_list_sims": m.list_sims.astype(np.float32) if has else np.zeros((0, MAP_NEIGHBOURS), np.float32),
        "move_map_lists_revision": revision if has else np.zeros(0, np.uint8)})


def move_map(library, *, seed: int = 0, progress: Progress | None = None) -> MoveMap:
    """``library``'s move map for its current revision: the stored one, or the
    stored one updated with the takes added since (see :func:`update_map`) and
    stored again. A library that cannot be written to keeps nothing (the map
    is returned all the same)."""
    revision = library.revision
    old = stored_map(library)
    ids = np.asarray(library.ids, dtype=np.int64)
    if old is not None and old.revision == revision and np.array_equal(old.ids, ids):
        return old
    if old is not None and np.array_equal(old.ids, ids):  # a revision with the same segments
        m = replace(old, revision=revision, relaid=False)
    else:
        m = update_map(library.features, ids, old, revision, seed=seed, progress=progress)
    try:
        store_map(library, m)
    except Exception as err:  # a read-only library: the map is made again next time
        log.warning("move map not stored with the library: %s", err)
    return m
