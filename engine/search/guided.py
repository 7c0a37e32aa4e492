"""Guided pages: how the Focus settings gentle, quick and instant pick a page (SPEC §4, beyond the paper).

The paper's eq. 1 reads a Good mark as "show me moves like this one". A
creator who marks one move of six says more: *this one is nearer to what I
want than the other five*. Each Search press is read as that choice, under
the usual model of choosing among options (Luce's choice axiom, as in
Bradley–Terry): if the creator had move ``x`` in mind, they would pick ``g``
from the moves ``C`` before them with probability
``exp(β Sim(x, g)) / Σ_{s ∈ C} exp(β Sim(x, s))``. The evidence a press
gives against ``x`` is the negative log of that,

    v_j(x) = log Σ_{s ∈ C_j} exp(β Sim(x, s)) − log Σ_{g ∈ G_j} exp(β Sim(x, g))  ≥ 0

with ``G_j`` the Good marks press ``j`` added and ``C_j`` those together with
the page's moves left unmarked. A move much more like a passed-over move than
like the chosen one gets strong evidence against it; a move like none of them
gets ``log |C_j|`` (the choice said little about it); one like the chosen
move gets almost none. "Not like this" on ``b`` is the choice the other way
round, the page's other moves (those not marked Not like this) kept over
``b``, with a virtual "none of these" at ``Sim = 0`` so that a page marked
all Not like this still counts:

    w_j(x) = log(1 + Σ_{s ∈ K_j ∪ B_j} e^{β Sim(x, s)}) − log(1 + Σ_{s ∈ K_j} e^{β Sim(x, s)})

A move's *plausibility* is ``p(x) = exp(−(V(x) − min V))``, ``V`` the sum of
every press's evidence (the likelihood of all the choices, relative to the
least contradicted unshown move, which has p = 1). ``β`` is the Focus's
sharpness: how firmly one choice narrows the pages. A comparison whose mark
has since been taken back is dropped.

*Several Good marks on one page* weigh more than one: the evidence of a press
that adds ``n`` Good marks is ``v_j × n^SEVERAL_MARKS_POWER``
(:func:`marks_weight`; 1 for one mark, so a creator who marks one move a page,
as ``experiment taste``'s does, sees exactly the pages as before). Read as one
choice of the set ``G_j``, a page with three of six marked says only
``log 2`` against a move like none of them, so moves unlike everything shown
kept half their weight and filled the pages of a creator who wants a whole
category (``experiment style``). Tuned on half the categories (the generated
two-style library of ``tests/test_style.py``, the Bandai routine and the
cmu_cgspeed folder; 40-50 creators each), precision after seen went from
0.69 / 0.77 / 0.69 with power 0 to 0.84 / 0.79 / 0.71 with power 1 and
0.98 / 0.77 / 0.73 with power 2; on the other half (94_01, the salsa folder, a
generated routine of the demo's moves) from 0.53 / 0.90 / 0.73 to 0.60 / 0.96
/ 0.78 with power 2 (``docs/search.md``).

The page then *covers* the plausible moves: six picks, greedily, each adding
most to the weighted coverage

    gain(c) = Σ_x p(x) · max(0, cover(x) − D(x, c)) / Σ_x p(x),   cover(x) = min(1, min_{picks} D(x, ·))

(a greedy weighted k-medoids over the unshown moves), scored with the music as
in eq. 1: ``ρ'·rel(q, c) + (1 − ρ')·gain(c)``, with ``ρ' = ρ × music_with_marks``
once something is marked Good. After a mark the next page spreads over the
moves that the choice left likely, which is about a sixth of what was left: a
creator who keeps picking the nearest move closes in on it page by page.
While nothing is marked Good (and for Something different) the page is a
*variety* page instead (:func:`variety_pool`, :func:`spread_page`): the music
only chooses which moves may come, and the page spreads over them away from
everything shown (scored as above, the music outweighed the coverage, so the
first page followed the loudness and an unmarked Search showed the same
region again: ``bench/bench_variety.py``).

*Why* (``experiment taste`` on all of ``../shared/data/motions``, 376
segments as cut now, 200 simulated creators whose eye is not ``Sim``;
``docs/search.md`` has the tables and the commands): with this rule (Focus
quick) the move was found within five searches in 94–95% of sessions over
three seeds (median 2), against 28–39% without marks and 31–37% for random
pages; eq. 1 with the paper's Eros in 31%. On an earlier cut of the same
folder the fastest eq. 1 schedule tried found it in 70% (median 3), and a
first version of this rule scored each choice by a hinge,
``max(0, max_{others} Sim − max_G Sim)``; it reached 93% by search 5
but only 56% by search 2 (this rule 64%), because a move like *none* of the
page's moves kept p = 1, so the pages after a mark wandered off to unrelated
moves (their mean Sim to the mark: 0.66, against 0.72 here).

**Scale.** Coverage costs O(M²) for ``M`` candidate moves. When more than
``POPULATION`` moves are unshown, the page is chosen among a sample of
``POPULATION`` of them drawn with probability ∝ ``p`` (weighted sampling
without replacement, seeded by the session's press count and what it has
shown, so a replay draws the same sample), still weighted by ``p``: when
fewer moves than the sample's size are plausible, the sample must take some
implausible ones too, and equal weights would let them decide the page
(measured on an earlier cut of the real library with the sample forced to
128 or 256 of its moves: success@5 0.79 with equal weights, 0.93 with ``p``,
0.94 exact; the
sample's size is chosen by that: 256 costs a sixth of a pass over 100,000
moves). Below that,
every unshown move takes part.
"""
from __future__ import annotations

import math

import numpy as np

POPULATION = 256
SEVERAL_MARKS_POWER = 2  # a press's evidence × (its new Good marks)^this (see *Several Good marks*)
# A variety page's radius is a median nearest-neighbour distance, so some
# candidate is often exactly that far, to float32 rounding (its Sim comes from
# two different computations): it counts as far enough.
RADIUS_TOLERANCE = 1e-6


def choice_evidence(sims_all, sims_kept, beta: float, none_option: bool = False) -> np.ndarray:
    """One choice's evidence against each library move: ``(N,) float32``,

        log Σ_{all} e^{β Sim} − log Σ_{kept} e^{β Sim}   (≥ 0),

    ``sims_all (N, a)`` against every option the creator had, ``sims_kept (N, b)``
    against those they kept (a subset). ``none_option`` adds a virtual option
    at ``Sim = 0`` to both sums. Zeros when nothing was kept or when every
    option was (no choice was made)."""
    n, a = sims_all.shape
    b = sims_kept.shape[1]
    if (b == 0 and not none_option) or (a == b and not none_option) or a == 0:
        return np.zeros(n, dtype=np.float32)
    # The exponentials in float32, like Sim itself (β·Sim lies in [0, β]: nothing
    # over- or underflows), their sums and logs in float64: the evidence is a
    # difference of two nearly equal logs when the choice was the expected one.
    beta = np.float32(beta)
    lse = lambda s: _logsumexp(beta * np.asarray(s, dtype=np.float32), none_option)  # noqa: E731
    return np.maximum(lse(sims_all) - lse(sims_kept), 0.0).astype(np.float32)


def marks_weight(n_good: int) -> np.float32:
    """The weight of a press's choice evidence when it adds ``n_good`` Good marks: ``n^SEVERAL_MARKS_POWER``."""
    return np.float32(max(int(n_good), 1) ** SEVERAL_MARKS_POWER)


def _logsumexp(x, none_option: bool) -> np.ndarray:
    """Row-wise ``log(Σ e^x [+ e^0])`` of ``x (N, a) float32`` as float64, shifted
    by the row's maximum for range."""
    if x.shape[1] == 1 and not none_option:
        return x[:, 0].astype(np.float64)  # what the sum below gives for one term (x + log 1)
    top = x.max(axis=1) if x.shape[1] else np.zeros(len(x), dtype=x.dtype)
    if none_option:
        top = np.maximum(top, 0.0)
    total = np.exp(x - top[:, None]).sum(axis=1, dtype=np.float64)
    top = top.astype(np.float64)
    if none_option:
        total += np.exp(-top)
    return top + np.log(total)


def plausibility(evidence, available) -> np.ndarray:
    """``p = exp(−(V − min V))`` over the ``available`` rows, 0 elsewhere: ``(N,) float64``."""
    v = np.asarray(evidence, dtype=np.float64)
    p = np.zeros(len(v))
    if not available.any():
        return p
    lowest = v[available].min()
    p[available] = np.exp(-(v[available] - lowest))
    return p


def population(p, available, seed) -> tuple[np.ndarray, np.ndarray]:
    """The candidate rows (ascending) and their weights ``p``: every available row
    when there are at most ``POPULATION``, else a weighted sample of
    ``POPULATION`` rows (keys ``log(u) / p``, the largest kept)."""
    rows = np.flatnonzero(available)
    if len(rows) <= POPULATION:
        return rows, p[rows]
    u = np.random.default_rng(seed).random(len(rows))
    with np.errstate(divide="ignore", over="ignore"):
        keys = np.log(u) / p[rows]  # -inf where p underflowed to 0 (or nearly)
    keep = np.sort(np.argpartition(-keys, POPULATION - 1)[:POPULATION])
    return rows[keep], p[rows[keep]]


def variety_pool(rel, min_d, p, available, rho: float, pages: int, different: bool, page_size: int, seed):
    """The candidate rows (ascending) and weights of a *variety* page: the first
    page, a Search while nothing is marked Good, or Something different.

    ``rel (N,)`` the music fit, ``min_d (N,)`` each row's distance to the nearest
    move shown so far (1 when none), ``p (N,)`` the plausibility (below 1 only
    for moves like a Not like this mark), ``pages`` how many pages were shown.

    - Variety: the rows that fit the bar's loudness best, the top fraction
      ``1 − ρ / 4^pages`` of the unshown ones (ρ = 0.5: half on the first
      page, 7/8 on the next, then nearly all). The music decides *which* moves
      may come, the spread (:func:`spread_page`, away from ``min_d``) which of them
      do, so the page spreads over regions instead of following the loudness,
      and a creator who keeps pressing Search with nothing marked soon sees
      moves of every loudness.
    - Something different: the unshown rows at least as far from everything
      shown as the median unshown row is, whatever their loudness.

    At most ``POPULATION`` rows: a sample drawn ∝ ``p`` (:func:`population`)."""
    pool = np.asarray(available, dtype=bool).copy()
    rows = np.flatnonzero(pool)
    if len(rows) > page_size:
        if different:
            pool &= min_d >= np.median(min_d[rows])
        else:
            keep = max(page_size, int(math.ceil(len(rows) * (1.0 - rho / 4.0 ** pages))))
            if keep < len(rows):  # the ``keep`` best fits, ties to the lower row (O(N), no sort)
                r = rel[rows]
                cut = np.partition(r, len(r) - keep)[len(r) - keep]
                above = r > cut
                at = np.flatnonzero(r == cut)[:keep - int(above.sum())]
                pool[:] = False
                pool[rows[above]] = True
                pool[rows[at]] = True
    return population(p, pool, seed)


def spread_page(sims, weights, min_d, page_size: int, twin, take=None, take_shown=None) -> list[int]:
    """A variety page over one population: greedy picks; of the candidates at
    least a radius away from everything shown (``min_d (M,)``) and picked so
    far, the one that covers most of the population (the weighted coverage
    gain of :func:`pick_page`, ``weights (M,)``); when none is that far, the
    farthest. Ties to the lower index.

    *Why a radius:* pure farthest-point picks (k-centre) go to the sparsest
    moves, so a style whose moves differ among themselves filled the first
    page (5 of 6 Bandai moves in a library where they are 17%); coverage alone
    (k-medoids) puts several picks in the densest region (page 0 held pairs
    of salsa moves nearer than the library's median nearest-neighbour
    distance). The radius, the population's median nearest-neighbour distance,
    is what "far enough to be another region" means (twice that gave pages of
    mostly Bandai moves again: precision after seen 0.79 instead of 0.87 in
    ``bench/bench_variety.py``).

    *The takes* (``take (M,)``: each candidate's take as an index into
    ``take_shown (T,)``, the moves of each take shown for the bar before this
    page; both None: not used): of the candidates far enough, only those of
    the takes shown least may come. The later unmarked pages pass them
    (:func:`engine.search.guided_page.pick_guided_page`): the coverage alone is
    the same for every creator and favours sparse styles, so in the shared
    library six pages showed 13 of its 18 takes, one routine's moves to 1
    creator in 50, though most of them were a radius from everything shown.
    The page's own picks do not count: a routine's lead and follow (two takes,
    near copies) may then both come on one page, and a creator who wants the
    routine marks both (docs/decisions/032).
    ``sims (M, M)`` and ``twin (M,)`` as for :func:`pick_page`."""
    M = len(weights)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum() if w.sum() > 0 else np.full(M, 1.0 / max(M, 1))
    dist = 1.0 - np.asarray(sims, dtype=np.float64)
    far = np.minimum(1.0, np.asarray(min_d, dtype=np.float64))
    cover = far.copy()
    off = dist + np.eye(M) * 2.0
    radius = float(np.median(off.min(axis=1))) if M > 1 else 1.0
    counts = None if take is None else np.asarray(take_shown, dtype=np.int64)
    open_ = np.ones(M, dtype=bool)
    picks = []
    for _ in range(min(page_size, M)):
        if not open_.any():
            break
        new = open_ & (far >= radius - RADIUS_TOLERANCE)
        if new.any():
            if counts is not None:  # of the far enough, the takes shown least
                seen = counts[take]
                new &= seen == seen[new].min()
            gain = np.maximum(cover[None, :] - dist, 0.0) @ w
            best = int(np.argmax(np.where(new, gain, -np.inf)))
        else:
            best = int(np.argmax(np.where(open_, far, -np.inf)))
        picks.append(best)
        open_[best] = False
        if twin[best] >= 0:
            open_[twin[best]] = False
        np.minimum(far, dist[best], out=far)
        np.minimum(cover, dist[best], out=cover)
    return picks


def pick_page(sims, weights, rel, rho: float, page_size: int, twin) -> tuple[list[int], list[float]]:
    """Greedy weighted coverage over one population.

    ``sims (M, M)``: ``Sim`` among the candidates; ``weights (M,)``; ``rel (M,)``
    the music relevance; ``twin (M,)`` each candidate's mirror twin as an index
    into the candidates, or -1. Returns the picks (indices into the
    candidates, in order) and each pick's coverage gain. Ties go to the lower
    index."""
    w, total = coverage_weights(weights)
    dist = 1.0 - np.asarray(sims, dtype=np.float64)
    cover = np.ones(len(w))

    def take(best):
        np.minimum(cover, dist[best], out=cover)
    return greedy_page(lambda: np.maximum(cover[None, :] - dist, 0.0) @ w / total, take, rel, rho, page_size, twin)


def coverage_weights(weights) -> tuple[np.ndarray, float]:
    """A coverage's weights ``(M,) float64`` and their total: every candidate alike when none weighs."""
    w = np.asarray(weights, dtype=np.float64)
    total = float(w.sum())
    if total <= 0.0:
        return np.ones(len(w)), float(len(w))
    return w, total


def greedy_page(gain, take, rel, rho: float, page_size: int, twin) -> tuple[list[int], list[float]]:
    """Six picks (``page_size``), greedily: each the open candidate of the best
    ``rho·rel + (1 − rho)·gain()`` (``gain() (M,)``, recomputed after every pick),
    ties to the lower index; ``take(best)`` updates what ``gain`` reads, and a
    pick's mirror twin (``twin (M,)``, an index or -1) leaves the page. Returns
    the picks and each pick's gain."""
    rel = np.asarray(rel, dtype=np.float64)
    M = len(rel)
    open_ = np.ones(M, dtype=bool)
    picks, gains = [], []
    for _ in range(min(page_size, M)):
        if not open_.any():
            break
        g = gain()
        best = int(np.argmax(np.where(open_, rho * rel + (1.0 - rho) * g, -np.inf)))
        picks.append(best)
        gains.append(float(g[best]))
        open_[best] = False
        if twin[best] >= 0:
            open_[twin[best]] = False
        take(best)
    return picks, gains
