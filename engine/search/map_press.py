"""What the move map asks of a search: a page from a region of the map, and the
search's current preference over every move (``SearchSession.region_page`` and
``SearchSession.preference`` delegate here; the functions take the session as
their first argument, as the methods they back, like :mod:`engine.search.session_state`).

*A page from a region* (a click or a lasso on the map): one press, recorded like
any other (its marks given, ``k += 1``, ``from_json`` replays it from the page
it recorded), whose page is six moves of the region spread over it as a variety
page is (:func:`engine.search.guided.spread_page`: far from what was shown for
the bar and covering the region), weighted by the plausibility the marks give
(guided focuses) so that, of a region, the moves the marks favour come first.
Moves of the region not shown yet come first; when fewer than a page are left
the region's shown moves fill it (the creator asked for that region).

*The preference* (the map's soft heat): the score that ranks the next page,
per library row, rescaled to [0, 1] over the moves the next page can come from
(not shown yet, and let through by the search's filter; the others: 0). Eq. 1
(focus "paper"): ``ρ·rel + (1 − ρ)·(τ·min_D + (1 − τ)·(max Sim_L − max Sim_N))``.
Guided focuses: ``ρ'·rel + (1 − ρ')·p``, ``p`` the plausibility of
:mod:`engine.search.guided` from the same evidence the next page is picked with
(:func:`engine.search.guided_page.pick_guided_page`: the marks' choices plus the
tempo term learned from them, :mod:`engine.search.tempo_feedback`); while
nothing is marked Good (a variety page, which goes far from what was shown)
``p·min_D`` takes ``p``'s place.
"""
from __future__ import annotations

import numpy as np

from engine.search import guided
from engine.search.guided_page import tempo_term
from engine.search.similarity import similarity_matrix


def region_page(self, seg_ids, good=(), bad=(), parts=None) -> list[int]:
    """The press of :meth:`engine.search.session.SearchSession.region_page`."""
    if not self.pages:
        raise RuntimeError("region_page() before first_page()")
    region = np.unique(self.rows_of(seg_ids))
    if not len(region):
        raise ValueError("a page from a region needs at least one move of the region")
    marks = self._changes(good, (), bad, (), parts)
    self.k += 1
    self._fold(marks)
    self.tau = self.focus.tau_decay ** self.k
    rows = _region_rows(self, region)
    self.reasons = {int(i): ("new", None) for i in self._ids[rows]}
    self._record(rows, marks)
    return list(self.page)


def _region_rows(self, region: np.ndarray) -> np.ndarray:
    unshown = region[self._available[region]]
    if len(unshown) < self.page_size:  # the region's shown moves fill the page
        shown = region[~self._available[region]]
        pool = np.sort(np.concatenate([unshown, shown[:self.page_size - len(unshown)]]))
    else:
        pool = unshown
    mask = np.zeros(len(self._ids), dtype=bool)
    mask[pool] = True
    p = guided.plausibility(self._evidence, mask) if self.focus.guided else mask.astype(np.float64)
    seed = [self.k, len(self.shown), len(self._ids), len(region)]
    rows, w = guided.population(p, mask, seed)
    sims = similarity_matrix(self._feats, rows, rows, self.measure)
    twin_row = self._mirror_row[rows]
    at = np.clip(np.searchsorted(rows, twin_row), 0, len(rows) - 1)
    twin = np.where((twin_row >= 0) & (rows[at] == twin_row), at, -1)
    picks = guided.spread_page(sims, w, self._min_d[rows], self.page_size, twin)
    return rows[np.asarray(picks, dtype=np.int64)]


def preference(self) -> np.ndarray:
    """The score of :meth:`engine.search.session.SearchSession.preference`: ``(N,) float32``."""
    rho, tau = self.weights()
    min_d = np.minimum(self._min_d, 1.0).astype(np.float64)
    rel = self._rel.astype(np.float64)
    avail = self._available & self._allowed  # what the next page can come from
    if self.focus.guided:
        tempo = tempo_term(self)[0] if self.good else None  # the page's own evidence (guided_page)
        p = guided.plausibility(self._evidence if tempo is None else self._evidence + tempo, avail)
        score = rho * rel + (1.0 - rho) * (p if self.good else p * min_d)
    else:
        taste = self._max_sim_l.astype(np.float64) - self._max_sim_n
        score = rho * rel + (1.0 - rho) * (tau * min_d + (1.0 - tau) * taste)
    out = np.zeros(len(score), dtype=np.float32)
    if avail.any():
        s = score[avail]
        lo, hi = s.min(), s.max()
        out[avail] = (s - lo) / (hi - lo) if hi > lo else 1.0
    return out
