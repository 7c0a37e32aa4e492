"""Relevance feedback on the tempo: a weight learned per session from the Good marks (issue 25).

The "moves" ``Sim`` compares moves sampled in their own beats, so it is blind
to the tempo on purpose: the same figure danced at 120 or 170 BPM is the same
move. A creator who wants the moves of one routine, or of one take, wants its
tempo too, and only their marks can say so. The field's usual answer is to
re-weight the feature groups by what the relevant examples share (Rocchio's
query moved towards the relevant examples; the MARS system's per-feature
weights, Rui et al. 1998). Here the group is the take's tempo:

- *Affinity* of two moves: ``a(x, s) = exp(−½ (ln(bpm_x / bpm_s) / TEMPO_WIDTH)²)``,
  1 at the same tempo, 0.61 at 1% apart, 0.01 at 3%.
- *The weight* ``γ`` is the one of ``WEIGHTS`` under which the choices already
  made are most likely, in the choice model the guided pages use
  (:mod:`engine.search.guided`, Luce's rule with utility ``γ·a``): every Good
  mark in turn stands for the move wanted, and the choice of each press's
  other Good marks from the moves before the creator is scored (a
  leave-one-out pseudo-likelihood). It must beat ``γ = 0`` by a likelihood-ratio
  test (``EVIDENCE_MARGIN``), so a creator who marks whatever looks like one
  move, at any tempo, keeps no tempo term; one who marks the moves of a
  routine, all at its tempo, while passing over moves at other tempi, gets it.
- *The evidence* it adds against a move is Rocchio's distance to the relevant
  examples in the choice model's units, ``γ (1 − max_{g ∈ Good} a(x, g))``, once
  per press and weighed as the press's Good marks are
  (:func:`engine.search.guided.marks_weight`), as the choices' own evidence is.

*Why* (``experiment style``, tuned on half the categories; docs/decisions/021):
with the choice model's own form of the evidence (``log Σ_C e^{γa} − log Σ_G
e^{γa}``) a move at another tempo than every option gets only ``log |C|/|G|``,
and the pages barely moved; the distance form is what keeps them at the tempo.

Cost: no pass over the feature memory; ``O(N × Good marks)`` exponentials per
press once ``MIN_MARKS`` Good marks stand.
"""
from __future__ import annotations

import numpy as np

from engine.search.guided import coverage_weights, greedy_page, marks_weight

TEMPO_WIDTH = 0.01  # ln-tempo scale of the affinity
WEIGHTS = (0.0, 2.0, 5.0, 10.0, 20.0)  # γ tried
EVIDENCE_MARGIN = 1.92  # log-likelihood a γ > 0 must gain over γ = 0 (χ²₁ at 5%, halved)
# Good marks before a weight is learned: two marks from one take pass the test by coincidence (a creator
# after one move often marks two of its own take), three rarely (docs/decisions/021).
MIN_MARKS = 3
# While one Good mark stands (no weight can be learned from it), this many of the next page's places go
# to moves at its tempo, the rest to Sim's coverage as before: a creator who wants the mark's routine
# can mark three more at once and the weight is learned at the next press; one who wants the move at
# any tempo keeps three places of Sim's (docs/decisions/038: 2 or 3 places, not after two marks).
FIRST_MARK_PLACES = 3
SAME_TEMPO = 0.5  # the least affinity of one press's marks that counts as one tempo (1.2 % apart)
FIRST_MARK_WEIGHT = 10.0  # the γ those places are picked under (5 or 20: precision within 0.02)


def row_tempi(library) -> np.ndarray | None:
    """``(N,) float64`` ln BPM of each library row's take, or None when the library
    does not know its takes' tempi (``library.takes`` with ``bpm``, ``features.take``)."""
    takes = getattr(library, "takes", None)
    take_of = getattr(library.features, "take", None)
    if takes is None or take_of is None:
        return None
    bpm = {int(t.id): float(t.bpm) for t in takes}
    take_of = np.asarray(take_of, dtype=np.int64)
    if not len(take_of) or not all(int(t) in bpm and bpm[int(t)] > 0 for t in np.unique(take_of)):
        return None
    keys = np.array(sorted(bpm))
    values = np.log(np.array([bpm[k] for k in keys]))
    return values[np.searchsorted(keys, take_of)]


def choices(history, good_now) -> list[tuple[list[int], list[int]]]:
    """The presses' choices still standing, in library rows: ``[(options, chosen)]``
    per press whose Good marks still stand (``history``: the session's entries in
    rows, each ``{"good": rows, "page": rows}``; the page before a press is the
    previous entry's; ``good_now``: the rows marked Good now)."""
    out = []
    for prev, h in zip(history, history[1:]):
        chosen = [r for r in h["good"] if r in good_now]
        if chosen:
            out.append((list(dict.fromkeys([r for r in prev["page"] if r not in good_now] + chosen)), chosen))
    return out


def affinity(z, rows_a, rows_b) -> np.ndarray:
    """``(A, B) float64`` tempo affinity of library rows (``z``: :func:`row_tempi`)."""
    d = (z[np.asarray(rows_a, dtype=np.int64)][:, None] - z[np.asarray(rows_b, dtype=np.int64)][None, :]) / TEMPO_WIDTH
    return np.exp(-0.5 * d * d)


def _lse(x) -> float:
    top = x.max()
    return float(top + np.log(np.exp(x - top).sum()))


def learned_weight(z, presses) -> float:
    """The ``γ`` of ``WEIGHTS`` under which the choices are most likely (see the
    module), 0 unless it beats no tempo term by ``EVIDENCE_MARGIN``."""
    marks = [r for _, chosen in presses for r in chosen]
    if len(marks) < MIN_MARKS:
        return 0.0
    gammas = np.asarray(WEIGHTS, dtype=np.float64)
    ll = np.zeros(len(gammas))
    for options, chosen in presses:
        for ref in marks:  # ``ref`` stands for the move wanted; it is not an option of its own choice
            got = [r for r in chosen if r != ref]
            if not got:
                continue
            a_opt = affinity(z, [ref], [r for r in options if r != ref])[0]
            a_got = affinity(z, [ref], got)[0]
            ll += [_lse(g * a_got) - _lse(g * a_opt) for g in gammas]
    best = int(np.argmax(ll))
    return float(gammas[best]) if ll[best] - ll[0] > EVIDENCE_MARGIN else 0.0


def tempo_evidence(z, presses) -> tuple[np.ndarray, float]:
    """The tempo term of the evidence against every row, ``(N,) float32`` (≥ 0),
    and the weight ``γ`` it was computed with (0: zeros)."""
    gamma = learned_weight(z, presses)
    if gamma == 0.0:
        return np.zeros(len(z), dtype=np.float32), 0.0
    marks = sorted({r for _, chosen in presses for r in chosen})
    near = np.zeros(len(z))
    for a in range(0, len(z), 8192):  # blocks: (8192, marks) at a time, not (N, marks)
        near[a:a + 8192] = affinity(z, np.arange(a, min(len(z), a + 8192)), marks).max(axis=1)
    weight = float(sum(marks_weight(len(chosen)) for _, chosen in presses))
    return (weight * gamma * (1.0 - near)).astype(np.float32), gamma


def places_at_tempo(z, n_good: int, new) -> int:
    """How many of the next page's places go to the Good marks' tempo while no weight is
    learned: ``FIRST_MARK_PLACES`` while exactly one Good mark stands, or when the press
    being answered marked several Good all at one tempo (``new``, rows; a creator who
    marks up to three a page may leave a fourth of the routine unmarked, which the
    learned weight's test reads as passed over); else none."""
    if n_good == 1:
        return FIRST_MARK_PLACES
    if len(new) >= 2 and float(affinity(z, new, new).min()) >= SAME_TEMPO:
        return FIRST_MARK_PLACES
    return 0


def pick_page_at_tempo(sims, sims_t, w, w_t, rel, rho: float, page_size: int, twin, at_tempo: int):
    """Greedy weighted coverage (:func:`engine.search.guided.pick_page`) whose last
    ``at_tempo`` picks cover under the tempo-weighted ``sims_t`` and weights ``w_t``
    (every pick lowers both coverages). Returns the picks and their gains."""
    (w, total), (w_t, total_t) = coverage_weights(w), coverage_weights(w_t)
    dist = 1.0 - np.asarray(sims, np.float64)
    dist_t = 1.0 - np.asarray(sims_t, np.float64)
    cover, cover_t = np.ones(len(w)), np.ones(len(w))
    taken = [0]

    def gain():
        if taken[0] < page_size - at_tempo:
            return np.maximum(cover[None, :] - dist, 0.0) @ w / total
        return np.maximum(cover_t[None, :] - dist_t, 0.0) @ w_t / total_t

    def take(best):
        taken[0] += 1
        np.minimum(cover, dist[best], out=cover)
        np.minimum(cover_t, dist_t[best], out=cover_t)
    return greedy_page(gain, take, rel, rho, page_size, twin)
