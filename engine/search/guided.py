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

The page then *covers* the plausible moves: six picks, greedily, each adding
most to the weighted coverage

    gain(c) = Σ_x p(x) · max(0, cover(x) − D(x, c)) / Σ_x p(x),   cover(x) = min(1, min_{picks} D(x, ·))

(a greedy weighted k-medoids over the unshown moves), scored with the music as
in eq. 1: ``ρ'·rel(q, c) + (1 − ρ')·gain(c)``, with ``ρ' = ρ × music_with_marks``
once something is marked Good. So the first page spreads over the library
(where the loudness allows); after a mark the next page spreads over the
moves that the choice left likely, which is about a sixth of what was left: a
creator who keeps picking the nearest move closes in on it page by page.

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

import numpy as np

POPULATION = 256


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
    with np.errstate(divide="ignore"):
        keys = np.log(u) / p[rows]  # -inf where p underflowed to 0
    keep = np.sort(np.argpartition(-keys, POPULATION - 1)[:POPULATION])
    return rows[keep], p[rows[keep]]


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
