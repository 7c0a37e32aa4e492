"""Guided pages: how the Focus settings gentle, quick and instant pick a page (SPEC §4, beyond the paper).

The paper's eq. 1 reads a Good mark as "show me moves like this one". A
creator who marks one move of six says more: *this one is nearer to what I
want than the other five*. Each Search press is read as that comparison. A
library move ``x`` that is more like one of the passed-over moves than like the
chosen one is evidence against ``x`` being what the creator has in mind:

    v_j(x) = max(0, max_{s ∈ O_j} Sim(x, s) − max_{g ∈ G_j} Sim(x, g))

for press ``j`` with the Good marks ``G_j`` it added and ``O_j``, the moves of
the page on screen that were left unmarked. "Not like this" on ``b`` is the
comparison the other way round: the page's other moves (those not marked Not
like this) are preferred to ``b``,

    w_j(x) = max(0, max_{b ∈ B_j} Sim(x, b) − max_{s ∈ P_j \\ N_j} Sim(x, s))

(the second maximum 0 when the whole page was marked). A move's *plausibility*
is ``p(x) = exp(−κ (V(x) − min V))`` with ``V`` the sum of every press's
terms and ``κ`` the Focus's sharpness (the most plausible unshown move has
p = 1). A comparison whose mark has since been taken back is dropped.

The page then *covers* the plausible moves: six picks, greedily, each adding
most to the weighted coverage

    gain(c) = Σ_x p(x) · max(0, cover(x) − D(x, c)) / Σ_x p(x),   cover(x) = min(1, min_{picks} D(x, ·))

(a greedy weighted k-medoids over the unshown moves), scored with the music as
in eq. 1: ``ρ'·rel(q, c) + (1 − ρ')·gain(c)``, with ``ρ' = ρ × music_with_marks``
once something is marked Good. So the first page spreads over the library
(where the loudness allows); after a mark the next page spreads over the
moves nearer the chosen one than the passed-over ones, which is about a sixth
of what was left: a creator who keeps picking the nearest move halves and
halves again towards it. With κ → 0 the marks are ignored; large κ trusts
every choice completely.

*Why* (``experiment taste`` on all of ``../shared/data/motions``, 406
segments, 200 simulated creators whose eye is not ``Sim``; ``docs/search.md``):
eq. 1 with the fastest schedule found the move within five searches in 70% of
sessions (median 3), this rule in 93% (median 2), against 31% without marks
and 32% for random pages.

**Scale.** Coverage costs O(M²) for ``M`` candidate moves. When more than
``POPULATION`` moves are unshown, the page is chosen among a sample of
``POPULATION`` of them drawn with probability ∝ ``p`` (weighted sampling
without replacement, seeded by the session's press count and what it has
shown, so a replay draws the same sample); the sample then stands for the
plausible moves with equal weights. Below that, every unshown move takes
part, with weight ``p``.
"""
from __future__ import annotations

import numpy as np

POPULATION = 1024


def comparison(sims_others, sims_preferred) -> np.ndarray:
    """One press's evidence against each library move: ``max(0, max others − max preferred)``.

    ``sims_others (N, a)`` and ``sims_preferred (N, b)`` are ``Sim`` against
    the passed-over and the preferred moves. ``(N,) float32``; zeros when
    there are no others; with no preferred moves, the others' maximum itself."""
    n = sims_others.shape[0]
    if sims_others.shape[1] == 0:
        return np.zeros(n, dtype=np.float32)
    worst = sims_others.max(axis=1)
    best = sims_preferred.max(axis=1) if sims_preferred.shape[1] else np.zeros(n, dtype=np.float32)
    return np.maximum(worst - best, 0.0).astype(np.float32)


def plausibility(evidence, available, kappa: float) -> np.ndarray:
    """``p = exp(−κ (V − min V))`` over the ``available`` rows, 0 elsewhere: ``(N,) float64``."""
    v = np.asarray(evidence, dtype=np.float64)
    p = np.zeros(len(v))
    if not available.any():
        return p
    lowest = v[available].min()
    p[available] = np.exp(-float(kappa) * (v[available] - lowest))
    return p


def population(p, available, seed) -> tuple[np.ndarray, np.ndarray]:
    """The candidate rows (ascending) and their weights: every available row with
    weight ``p`` when there are at most ``POPULATION``, else a weighted sample
    of ``POPULATION`` rows (keys ``log(u) / p``, the largest kept) with weight 1."""
    rows = np.flatnonzero(available)
    if len(rows) <= POPULATION:
        return rows, p[rows]
    u = np.random.default_rng(seed).random(len(rows))
    with np.errstate(divide="ignore"):
        keys = np.log(u) / p[rows]  # -inf where p underflowed to 0
    keep = np.sort(np.argpartition(-keys, POPULATION - 1)[:POPULATION])
    return rows[keep], np.ones(POPULATION)


def pick_page(sims, weights, rel, rho: float, page_size: int, twin) -> tuple[list[int], list[float]]:
    """Greedy weighted coverage over one population.

    ``sims (M, M)``: ``Sim`` among the candidates; ``weights (M,)``; ``rel (M,)``
    the music relevance; ``twin (M,)`` each candidate's mirror twin as an index
    into the candidates, or -1. Returns the picks (indices into the
    candidates, in order) and each pick's coverage gain. Ties go to the lower
    index."""
    M = len(weights)
    w = np.asarray(weights, dtype=np.float64)
    total = w.sum()
    if total <= 0.0:
        w, total = np.ones(M), float(M)
    dist = 1.0 - np.asarray(sims, dtype=np.float64)
    cover = np.ones(M)
    open_ = np.ones(M, dtype=bool)
    picks, gains = [], []
    rel = np.asarray(rel, dtype=np.float64)
    for _ in range(min(page_size, M)):
        if not open_.any():
            break
        gain = np.maximum(cover[None, :] - dist, 0.0) @ w / total
        score = np.where(open_, rho * rel + (1.0 - rho) * gain, -np.inf)
        best = int(np.argmax(score))
        picks.append(best)
        gains.append(float(gain[best]))
        open_[best] = False
        if twin[best] >= 0:
            open_[twin[best]] = False
        np.minimum(cover, dist[best], out=cover)
    return picks, gains
