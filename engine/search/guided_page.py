"""How a guided session picks its next page (``SearchSession._pick_guided_page`` delegates
here; the function takes the session as its first argument, as the method it backs, like
:mod:`engine.search.map_press`).

The rule is :mod:`engine.search.guided`'s: the page covers the moves the
presses' choices leave plausible, or, while nothing is marked Good (and for
Something different), spreads over the moves that fit the bar's loudness, far
from what was shown. Two things are read from the marks here:

- *Marks all on one body part* (:func:`engine.search.mark_columns.cover_part`):
  the page is chosen on that part's ``Sim``, not the whole body's, and by
  :func:`engine.search.near_page.pick_near_page`: the six most likely to hold
  one of the wanted move's nearest, a move beside one already shown weighing
  little (docs/decisions/025). "Near" is ranked by the choice model's utility on
  the part (:mod:`engine.search.part_choice`, "moves"), the one the marks'
  evidence is read with (docs/decisions/037).
- *The tempo* (:mod:`engine.search.tempo_feedback`): when the Good marks'
  choices are best explained by a tempo they share, a weight ``γ`` learned from
  them adds a tempo term to the evidence, and the coverage's similarity takes
  the same weight, ``Sim · exp(−γ (1 − a) / β)`` (``a`` the tempo affinity,
  ``β`` the focus's sharpness: the tempo in the choice model's own units), so
  that the picks, not only the plausibility, stay at that tempo.
"""
from __future__ import annotations

import numpy as np

from engine.library.features import WHOLE_BODY
from engine.search import guided, near_page, part_choice, tempo_feedback
from engine.search.mark_columns import cover_part
from engine.search.similarity import part_lengths, similarity_matrix


def tempo_term(self) -> tuple[np.ndarray | None, float, np.ndarray | None]:
    """The session's learned tempo evidence ``(N,) float32``, its weight ``γ`` and
    the rows' ln tempi (``None, 0.0, None`` while fewer than ``MIN_MARKS`` Good
    marks stand, or when the library does not know its takes' tempi)."""
    if len(self.good) < tempo_feedback.MIN_MARKS:
        return None, 0.0, None
    z = tempo_feedback.row_tempi(self.library)
    if z is None:
        return None, 0.0, None
    history = [{"good": self.rows_of(h["good"]).tolist(), "page": self.rows_of(h["page"]).tolist()}
               for h in self._history]
    # The press being answered is not in the history yet (it is recorded with the page it gets): its
    # new Good marks were chosen from the last page shown, and they count now, not one press later.
    now = new_good(self)
    if now:
        history.append({"good": now, "page": []})
    v, gamma = tempo_feedback.tempo_evidence(z, tempo_feedback.choices(history, set(self.rows_of(self.good).tolist())))
    return (v if gamma > 0 else None), gamma, z


def new_good(self) -> list[int]:
    """The rows of the Good marks the press being answered adds (not in the history yet)."""
    recorded = {int(r) for h in self._history for r in self.rows_of(h["good"]).tolist()}
    return [r for r in self.rows_of(self.good).tolist() if r not in recorded]


def shown_takes(self, rows) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Each of ``rows``' take as an index into the counts of moves shown for the bar
    per take, ``(M,) int64`` and ``(T,) int64`` (:func:`engine.search.guided.spread_page`);
    ``None, None`` when the library does not say which take a row is of."""
    take_of = getattr(self._feats, "take", None)
    if take_of is None or len(take_of) != len(self._ids):
        return None, None
    take_of = np.asarray(take_of, dtype=np.int64)
    shown = take_of[self.rows_of(self.shown)]
    names, label = np.unique(np.concatenate([take_of[rows], shown]), return_inverse=True)
    return label[:len(rows)], np.bincount(label[len(rows):], minlength=len(names))


def part_near(self, rows, cols, sims_part, part: str, gamma: float, z) -> np.ndarray:
    """``(len(rows), len(cols)) float32``: how near each of ``cols`` is to each of ``rows`` on
    ``part`` for the page after part marks, in the choice model's utility
    (:func:`engine.search.part_choice.part_utility`, ``sims_part`` the part's ``Sim``), less the
    tempo term ``γ (1 − a)`` when the session learned one: only the ranks are read."""
    whole = similarity_matrix(self._feats, rows, cols, self.measure, compiled=True)
    lengths = part_lengths(self._feats, part)
    u = part_choice.part_utility(sims_part, whole, lengths[rows], lengths[cols], self.focus.beta)
    if gamma > 0:
        u -= np.float32(gamma) * (1.0 - tempo_feedback.affinity(z, rows, cols)).astype(np.float32)
    return u


def pick_guided_page(self) -> np.ndarray:
    """The rows of the next guided page (:mod:`engine.search.guided`); sets ``self.reasons``."""
    rho = self.weights()[0]
    avail = self._available & self._allowed
    seed = [self.k, len(self.shown), len(self._ids)]
    variety = self._different or not self.good
    tempo, gamma, z = (None, 0.0, None) if variety else tempo_term(self)
    p = guided.plausibility(self._evidence if tempo is None else self._evidence + tempo, avail)
    if variety:
        rows, w = guided.variety_pool(self._rel, self._min_d, p, avail, rho, len(self.pages),
                                      self._different, self.page_size, seed)
    else:
        rows, w = guided.population(p, avail, seed)
    self.reasons = {}
    if not len(rows):
        return rows
    # The first page does not wait for the compiled kernel (similarity.warm); marks all on one part cover on it.
    part = WHOLE_BODY if variety else cover_part(self.good, self.parts)
    sims = raw = similarity_matrix(self._feats, rows, rows, self.measure, compiled=self.k > 0, part=part)
    if gamma > 0:
        sims = sims * np.exp(-gamma / self.focus.beta * (1.0 - tempo_feedback.affinity(z, rows, rows)))
    twin_row = self._mirror_row[rows]
    at = np.clip(np.searchsorted(rows, twin_row), 0, len(rows) - 1)
    twin = np.where((twin_row >= 0) & (rows[at] == twin_row), at, -1)
    rel = self._rel[rows].astype(np.float64)
    if variety:  # the music chose the pool; the page spreads over it, away from what was shown
        take, take_shown = shown_takes(self, rows) if self.pages else (None, None)  # the first page: coverage alone
        picks = guided.spread_page(sims, w, self._min_d[rows], self.page_size, twin, take, take_shown)
        picks = rows[np.asarray(picks, np.int64)]
        self.reasons = {int(i): ("new", None) for i in self._ids[picks]}
        return picks
    z = tempo_feedback.row_tempi(self.library) if part == WHOLE_BODY and z is None else z  # tempo_term's, if read
    at_tempo = 0 if gamma > 0 or z is None else tempo_feedback.places_at_tempo(z, len(self.good), new_good(self))
    # One Good mark, or one press's at one tempo: some places at it (docs/decisions/038), unless every
    # candidate is at one tempo (the tempo-weighted coverage would be the plain one).
    if at_tempo and np.ptp(z[rows]) > 0:
        g = tempo_feedback.FIRST_MARK_WEIGHT
        w_t = w * np.exp(-g * (1.0 - tempo_feedback.affinity(z, rows, self.rows_of(self.good)).max(axis=1)))
        sims_t = sims * np.exp(-g / self.focus.beta * (1.0 - tempo_feedback.affinity(z, rows, rows)))
        picks, gains = tempo_feedback.pick_page_at_tempo(sims, sims_t, w, w_t, rel, rho, self.page_size, twin,
                                                         at_tempo)
    elif part == WHOLE_BODY:
        picks, gains = guided.pick_page(sims, w, rel, rho, self.page_size, twin)
    else:  # marks on one part: the page most likely to hold a near move of the wanted one, on the part
        shown = self.rows_of(self.shown)
        near = similarity_matrix(self._feats, rows, shown, self.measure, compiled=True, part=part)
        if self.measure == "moves":  # near by the choice model's own utility on the part (docs/decisions/037)
            sims, near = (part_near(self, rows, cols, s, part, gamma, z) for cols, s in ((rows, raw), (shown, near)))
        elif gamma > 0:
            near = near * np.exp(-gamma / self.focus.beta * (1.0 - tempo_feedback.affinity(z, rows, shown)))
        picks, gains = near_page.pick_near_page(sims, near, w, rel, rho, self.page_size, twin)
    for i, gain in zip(picks, gains):
        r = int(rows[i])
        if rho * rel[i] > (1.0 - rho) * gain:
            why = ("music", None)
        elif self.good and self._best_l[r] >= 0:
            why = ("like", int(self._best_l[r]))
        else:
            why = ("new", None)
        self.reasons[int(self._ids[r])] = why
    return rows[np.asarray(picks, dtype=np.int64)]
