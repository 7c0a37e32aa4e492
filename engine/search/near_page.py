"""The page after marks on one body part: the six most likely to hold one of the wanted move's nearest.

A creator who marks a move on the arms judges the arms, and takes a shown move
for the one in mind when it is among that move's few nearest on the part
(``experiment taste`` counts a session found when the target or one of its 3
nearest by the creator's eye is shown). The guided pages' coverage
(:func:`engine.search.guided.pick_page`, a weighted k-medoids on ``1 − Sim``)
spends picks on the middle of the plausible moves, and it forgets what was
shown: a move whose nearest neighbour was on an earlier page, unmarked or
passed over, still weighs in full, though had it been the one wanted the
creator would have found it. This rule reads both:

- *Near* is by rank, not by a ``Sim`` threshold: ``c`` is near ``x`` with
  probability ``q(x, c) = exp(−r / NEAR_REACH)``, ``r`` the rank of ``c`` among
  ``x``'s neighbours (0 for the nearest, ``q(x, x) = 1``), counted among the
  candidates and the moves shown so far. Ranks adapt to density (a dense
  region's "near" is closer) and are what the part's ``Sim`` gets right: on
  every shared take, the upper-body ``Sim``'s nearest, second and third are
  among the upper-body eye's 3 nearest for 0.91, 0.79 and 0.55 of the moves.
  The caller may pass any score that ranks alike: after "moves" part marks it
  is the choice model's utility on the part (docs/decisions/037).
- *Not found yet*: each candidate's weight ``p(x)`` is multiplied by
  ``Π_s (1 − q(x, s))`` over the moves ``s`` shown so far.
- *The page* is the six that most likely hold a near move of the wanted one,
  greedily (``Σ_x p'(x) (1 − Π_picks (1 − q(x, c)))``, submodular: greedy is
  within ``1 − 1/e`` of the best page), with the music as in ``pick_page``.

Why only for marks on a part (docs/decisions/025): with whole-body marks it
found the move sooner by search 2 but later by search 5 (0.95 → 0.92 on the
tuning half), as a sharp coverage of the wrong region does when the
whole-body ``Sim`` and the eye disagree about the first choice.

Cost: the ranks are a sort of the candidates' ``Sim`` rows, ``O(M (M + S) log)``
for ``M`` ≤ ``POPULATION`` candidates and ``S`` moves shown: no pass over the library.
"""
from __future__ import annotations

import numpy as np

from engine.search import guided

# The rank scale of "near": q = 1, 0.72, 0.51, 0.37 for ranks 0–3. Tuned on the even takes of seeds 0, 1, 3–9
# of experiment taste, upper-body marks (reach 2, 3, 4: s@2 0.80, 0.80, 0.795; docs/decisions/025).
NEAR_REACH = 3.0


def neighbour_ranks(sims, self_col) -> np.ndarray:
    """``(M, K) float64``: the rank of each column among row ``x``'s neighbours
    (0 the most similar, ties to the lower column), row ``x``'s own column
    (``self_col[x]``, or -1 when it has none) left out and set to -1."""
    S = np.asarray(sims, dtype=np.float64).copy()
    M = len(S)
    own = np.asarray(self_col, dtype=np.int64)
    has = own >= 0
    S[np.flatnonzero(has), own[has]] = -np.inf  # last: it is not its own neighbour
    order = np.argsort(-S, axis=1, kind="stable")
    R = np.empty(S.shape, dtype=np.float64)
    R[np.arange(M)[:, None], order] = np.arange(S.shape[1], dtype=np.float64)[None, :]
    R[np.flatnonzero(has), own[has]] = -1.0
    return R


def near_chance(ranks, reach: float = NEAR_REACH) -> np.ndarray:
    """``q = exp(−rank / reach)``, 1 for a move against itself (rank -1)."""
    q = np.exp(-np.maximum(ranks, 0.0) / reach)
    q[ranks < 0] = 1.0
    return q


def pick_near_page(sims, sims_shown, weights, rel, rho: float, page_size: int, twin,
                   reach: float = NEAR_REACH) -> tuple[list[int], list[float]]:
    """The page most likely to hold one of the wanted move's nearest (see the module).

    ``sims (M, M)``: ``Sim`` among the candidates; ``sims_shown (M, S)``: the
    candidates against the moves shown so far; ``weights (M,)`` their
    plausibility; ``rel``, ``rho``, ``page_size``, ``twin`` as for
    :func:`engine.search.guided.pick_page`. Returns the picks (indices into the
    candidates, in order) and each pick's gain in the chance of a near move."""
    M = len(weights)
    S = np.asarray(sims_shown, dtype=np.float64).reshape(M, -1)
    q = near_chance(neighbour_ranks(np.concatenate([np.asarray(sims, np.float64), S], axis=1),
                                    np.arange(M)), reach)
    q_cand, q_shown = q[:, :M], q[:, M:]
    w = np.asarray(weights, dtype=np.float64) * np.prod(1.0 - q_shown, axis=1)
    if w.sum() <= 0.0:  # every candidate is near something shown: their plausibility alone
        w = np.asarray(weights, dtype=np.float64)
    total = w.sum()
    if total <= 0.0:
        w, total = np.ones(M), float(M)
    miss = np.ones(M)

    def take(best):
        miss[:] *= 1.0 - q_cand[:, best]
    return guided.greedy_page(lambda: (w * miss) @ q_cand / total, take, rel, rho, page_size, twin)
