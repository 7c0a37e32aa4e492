"""The tempi of several takes of one import: each its own, one tempo per routine (takes danced together).

See :func:`estimate_tempi`. A take's own estimate is :mod:`engine.library.motion_tempo`'s;
where the bars start afterwards is :mod:`engine.library.cutting`'s.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from engine.library.cutting import align_downbeats, calm_downbeats
from engine.library.danced_together import danced_together, files_match, find_danced_together, pair_score
from engine.library.motion_beats import routine_sequence
from engine.library.motion_curves import analyse_curves
from engine.library.motion_tempo import BPM_GRID, MotionTempo, best_near, estimate_from_curves, score_grid

# Takes of one routine (imported as one, or found danced together) share one tempo from
# their pooled periodicity: the best within ROUTINE_CLOSE of the level its dancers count.
ROUTINE_CLOSE = 0.08


def estimate_tempi(
    motions: list,
    *,
    sources: Optional[list] = None,
    routine: Optional[bool] = None,
    positions: Optional[list] = None,
    partners: Optional[list] = None,
) -> list[MotionTempo]:
    """Tempi of several takes decided together (one import).

    - **Each take's level is its own** (:func:`estimate_from_curves`: the level its
      feet count, see ``motion_tempo.COUNT_STEPS_PER_BEAT``): the other takes of an
      import, or of the library, never move it (docs/decisions/014). Only takes found
      danced together (below) share anything.
    - **One beat sequence per routine.** ``routine=True``: all the takes are
      dancers of one routine. ``None`` (default): the takes found danced together
      (one capture: same frame rate, lengths within a few frames, speed curves
      lined up at a small lag, CMU-style names as support;
      :mod:`engine.library.danced_together`), whatever their own tempo estimates
      and folders. ``False``: never. A routine's takes share one tempo from their
      pooled periodicity, weighted by each take's periodicity strength, and one
      beat sequence from their pooled envelopes (:func:`routine_sequence`), each
      beat placed on the take's own minimum (:func:`_share_one_beat_sequence`);
      each take's ``danced_with`` names the others.

    ``partners``: takes already in the library that the new ones may have been danced
    with (:class:`engine.library.danced_together.LibraryPartner`); a new take (with its
    routine) found danced with one joins that take's tempo, beat sequence and bars, and
    the library take is not changed (:func:`_join_library_partner`).

    **Where bars start.** Each take's bars (a routine's: all its takes together,
    after :func:`align_downbeats`) start on its calmest beat phase
    (:func:`calm_downbeats`), so segments are cut, and joined, where the motion
    is smooth.
    """
    n = len(motions)
    sources = list(sources) if sources is not None else [None] * n
    analyses = [analyse_curves(motions[i].world_positions() if positions is None or positions[i] is None
                         else positions[i], float(motions[i].fps)) for i in range(n)]
    out = [estimate_from_curves(a, source=s) for a, s in zip(analyses, sources)]
    groups = [] if routine is False else _routines(out, analyses, sources, forced=bool(routine))
    joined = [] if routine is False or not partners else _library_partners(out, analyses, sources, partners, groups)
    for members, partner, p_an in joined:
        _join_library_partner(out, analyses, sources, members, partner, p_an)
    taken = {i for members, _, _ in joined for i in members}
    groups = [g for g in groups if not taken.intersection(g)]
    for group in groups:
        _share_one_beat_sequence(out, analyses, sources, group)
    grouped = {i for g in groups for i in g} | taken  # a library partner's bars are kept as they are
    for grid in groups + [[i] for i in range(n) if i not in grouped]:
        calm_downbeats([out[i] for i in grid], [analyses[i] for i in grid])
    return out


def _routines(tempi, analyses, sources, forced) -> list[list[int]]:
    """Groups of takes (indices) that share one beat sequence: all of them when ``forced``
    (imported as one routine), else the takes found danced together from their files and
    motion (:func:`engine.library.danced_together.find_danced_together`), whatever their
    own tempo estimates say and whichever folder they are in."""
    ok = [i for i, t in enumerate(tempi) if t.periodicity_curve is not None]
    if forced:
        return [ok] if len(ok) > 1 else []
    return find_danced_together(analyses, sources, candidates=ok)


def _share_one_beat_sequence(out: list, analyses: list, sources: list, group: list) -> None:
    """The takes ``group`` of ``out`` (replaced in place) get one tempo and one beat sequence.

    **Tempo.** Their periodicity curves pooled, each weighted by its own periodicity strength
    (the metrical periodicity at its best tempo), so a calm dancer, whose movement repeats less
    clearly, does not drag the others; the level is the most periodic take's (the pooled
    evidence's best within ±``ROUTINE_CLOSE`` of its own estimate): a calm dancer's own
    estimate, maybe at another level, decides nothing.
    **Beats.** One sequence on their pooled minima envelopes (same weights,
    :func:`routine_sequence`), each take's beats on its own minima; "1" on the same beat
    (:func:`align_downbeats`). ``danced_with``: the other takes' sources.
    """
    weights = np.array([_periodicity_strength(out[i]) for i in group])
    if not np.any(weights > 0):
        weights = np.ones(len(group))
    curves = [out[i].periodicity_curve for i in group]
    m = min(len(c) for c in curves)
    pooled = np.average([c[:m] for c in curves], axis=0, weights=weights)
    _, _, score = score_grid(pooled)
    lead = group[int(np.argmax(weights))]
    # The level the dancers count (decision 014): the most periodic dancer's among those whose
    # feet said something, else the most periodic dancer's own estimate.
    counting = [j for j in range(len(group)) if out[group[j]].steps_per_beat is not None]
    level = out[group[max(counting, key=lambda j: weights[j])]].bpm if counting else out[lead].bpm
    shared = float(BPM_GRID[best_near(score, level, ROUTINE_CLOSE)])
    # The lead's clock: an instant is ``lag`` s later in take i's file (a capture trimmed by a few
    # frames). Takes whose files do not agree (a routine imported as one, captured apart) keep
    # their own clocks: a lag searched over their length difference would be any whole beat.
    offsets = np.array([0.0 if i == lead or not files_match(analyses[lead].fps, analyses[lead].n_frames,
                                                            analyses[i].fps, analyses[i].n_frames)
                        else -pair_score(analyses[lead], analyses[i])[1] for i in group])
    sequence = routine_sequence([analyses[i] for i in group], shared, weights=weights, offsets=offsets)
    for i, d in zip(group, offsets):
        out[i] = estimate_from_curves(analyses[i], source=sources[i], near=(shared, 0.001), curve=pooled,
                           shared_with=len(group), sequence=None if sequence is None else sequence - d)
        out[i].danced_with = tuple(str(sources[j]) for j in group if j != i and sources[j] is not None)
    align_downbeats([out[i] for i in group])


def _periodicity_strength(t: MotionTempo) -> float:
    """How clearly a take's movement repeats: its metrical periodicity at its own best tempo."""
    return max(0.0, float(t.candidates.get("periodicity", 0.0)))


def _library_partners(out, analyses, sources, partners, groups) -> list:
    """``[(members, partner, partner's curves)]``: the new takes (a routine found or imported
    together joins as a whole) danced with a library take, the first one each is found with."""
    p_an = [analyse_curves(p.motion.world_positions(), float(p.motion.fps)) for p in partners]
    found = {}
    for i, t in enumerate(out):
        if t.periodicity_curve is None:
            continue
        k = next((k for k, (p, a) in enumerate(zip(partners, p_an))
                  if danced_together(a, analyses[i], p.source, sources[i])), None)
        if k is not None:
            found[i] = k
    joined, done = [], set()
    for i, k in found.items():
        if i in done:
            continue
        members = next((g for g in groups if i in g), [i])
        done.update(members)
        joined.append((list(members), partners[k], p_an[k]))
    return joined


def _join_library_partner(out, analyses, sources, members, partner, p_an) -> None:
    """The new takes ``members`` count the library take ``partner``'s beats: its tempo, its
    beat sequence moved onto each take's clock (the lag their motion lines up at), each beat
    on the take's own minimum, and "1" on its downbeats (:func:`align_downbeats` with it as
    the reference, so it is not changed)."""
    bpm = float(partner.bpm)
    fps = float(partner.motion.fps)
    beats_s = np.asarray(partner.beat_frames, dtype=np.float64) / fps
    n_frames = int(partner.motion.n_frames)
    ref = MotionTempo(bpm=bpm, confidence=1.0, uncertain=False, beat_frames=np.asarray(partner.beat_frames, float),
                      warning=None, fps=fps, n_frames=n_frames, active=(0, n_frames))
    for i in members:
        # An instant is ``lag`` s later in take i's file; a member of a routine imported as one
        # whose file does not agree with the partner's keeps the partner's clock.
        matched = files_match(p_an.fps, p_an.n_frames, analyses[i].fps, analyses[i].n_frames)
        lag = pair_score(p_an, analyses[i])[1] if matched else 0.0
        t = estimate_from_curves(analyses[i], source=sources[i], near=(bpm, 0.001), sequence=beats_s + lag,
                                 shared_with=len(members) + 1)
        t.bpm = bpm  # the library take's, not its nearest grid step
        t.danced_with = (partner.source,) + tuple(str(sources[j]) for j in members if j != i and sources[j])
        out[i] = t
    align_downbeats([ref] + [out[i] for i in members], ref=ref)
