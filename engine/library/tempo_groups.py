"""The tempi of several takes of one import: each its own, one tempo per routine (takes danced together).

See :func:`estimate_tempi`. A take's own estimate is :mod:`engine.library.motion_tempo`'s;
where the bars start afterwards is :mod:`engine.library.cutting`'s.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from engine.library.cutting import align_downbeats, calm_downbeats
from engine.library.motion_beats import routine_sequence
from engine.library.motion_curves import analyse_curves
from engine.library.motion_tempo import BPM_GRID, MotionTempo, best_near, estimate_from_curves, score_grid

# Takes of one routine (danced together: same length, tempi close) share one tempo
# from their pooled periodicity when their own estimates lie within ROUTINE_CLOSE
# of each other and their durations within ROUTINE_LENGTH.
ROUTINE_CLOSE = 0.08
ROUTINE_LENGTH = 0.005


def estimate_tempi(
    motions: list,
    *,
    sources: Optional[list] = None,
    styles: Optional[list] = None,
    routine: Optional[bool] = None,
    positions: Optional[list] = None,
) -> list[MotionTempo]:
    """Tempi of several takes decided together (one import).

    - **Each take's level is its own** (:func:`estimate_from_curves`: the level its
      feet count, see ``motion_tempo.COUNT_STEPS_PER_BEAT``): the other takes of an
      import, or of the library, never move it (docs/decisions/014). Only takes found
      danced together (below) share anything.
    - **One tempo per routine.** ``routine=True``: all the takes are dancers of
      one routine and share one tempo from their pooled periodicity (each
      take's beats still follow its own minima). ``None`` (default): takes of
      one style whose durations agree within ``ROUTINE_LENGTH`` and whose
      tempi agree within ``ROUTINE_CLOSE`` (or at an octave of it) are treated
      so automatically. ``False``: never. The dancers of a routine also count the
      same beats when they were captured together: one beat sequence from their
      pooled envelopes (:func:`routine_sequence`), each beat placed on the take's
      own minimum.

    ``styles``: a key per take; only takes with the same key can be one routine.

    **Where bars start.** Each take's bars (a routine's: all its takes together,
    after :func:`align_downbeats`) start on its calmest beat phase
    (:func:`calm_downbeats`), so segments are cut, and joined, where the motion
    is smooth.
    """
    n = len(motions)
    sources = list(sources) if sources is not None else [None] * n
    styles = list(styles) if styles is not None else [0] * n
    analyses = [analyse_curves(motions[i].world_positions() if positions is None or positions[i] is None
                         else positions[i], float(motions[i].fps)) for i in range(n)]
    out = [estimate_from_curves(a, source=s) for a, s in zip(analyses, sources)]
    groups = [] if routine is False else _routines(out, analyses, styles, forced=bool(routine))
    for group in groups:
        curves = [out[i].periodicity_curve for i in group]
        m = min(len(c) for c in curves)
        pooled = np.mean([c[:m] for c in curves], axis=0)
        _, _, score = score_grid(pooled)
        shared = float(BPM_GRID[int(np.argmax(score))])
        # The routine's level is what its dancers' feet count (each take's own level, when
        # its feet said something); without such evidence the pooled periodicity decides.
        counted = [out[i].bpm for i in group if out[i].steps_per_beat is not None]
        if counted:
            shared = float(BPM_GRID[best_near(score, float(np.median(counted)), ROUTINE_CLOSE)])
        for i in group:
            out[i] = estimate_from_curves(analyses[i], source=sources[i], near=(shared, 0.001), curve=pooled,
                               shared_with=len(group))
        sequence = routine_sequence([analyses[i] for i in group], float(np.median([out[i].bpm for i in group])))
        if sequence is not None:
            for i in group:
                out[i] = estimate_from_curves(analyses[i], source=sources[i], near=(shared, 0.001), curve=pooled,
                                   shared_with=len(group), sequence=sequence)
        align_downbeats([out[i] for i in group])
    grouped = {i for g in groups for i in g}
    for grid in groups + [[i] for i in range(n) if i not in grouped]:
        calm_downbeats([out[i] for i in grid], [analyses[i] for i in grid])
    return out


def _routines(tempi, analyses, styles, forced) -> list[list[int]]:
    """Groups of takes (indices) that share one tempo; see :func:`estimate_tempi`."""
    ok = [i for i, t in enumerate(tempi) if t.periodicity_curve is not None]
    if forced:
        return [ok] if len(ok) > 1 else []
    groups, used = [], set()
    for i in ok:
        if i in used:
            continue
        di = analyses[i].n_frames / analyses[i].fps
        g = [i] + [j for j in ok if j > i and j not in used and styles[j] == styles[i]
                   and abs(analyses[j].n_frames / analyses[j].fps - di) <= ROUTINE_LENGTH * di
                   and _same_tempo_any_octave(tempi[j].bpm, tempi[i].bpm)]
        if len(g) > 1:
            groups.append(g)
            used.update(g)
    return groups


def _same_tempo_any_octave(a: float, b: float) -> bool:
    """Tempi within ``ROUTINE_CLOSE`` of each other, or of each other's double or half: dancers
    of one routine each counted alone may count every beat or every other one (a calm dancer)."""
    return min(abs(np.log(a / b) - k) for k in (-np.log(2.0), 0.0, np.log(2.0))) <= np.log(1 + ROUTINE_CLOSE)
