"""The tempi of several takes decided together (one import): one level per style, one tempo per routine.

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
from engine.library.motion_tempo import (
    BPM_GRID,
    MAX_BPM,
    MIN_BPM,
    MIN_PERIODICITY,
    OCTAVE_TIE,
    PRIOR_CENTER_BPM,
    MotionTempo,
    best_near,
    estimate_from_curves,
    score_grid,
    tempo_warning,
)
from engine.messages import msg

# Group estimates (:func:`estimate_tempi`). Takes of one style may dance faster or
# slower than each other, but not at another metrical level: within one style
# group, every take's tempo is its own best within ±LEVEL_WINDOW of the level that
# the group's takes together support best. A take whose own evidence there is below
# LEVEL_MIN_SUPPORT of its best keeps its own estimate.
LEVEL_WINDOW = 0.12
LEVEL_MIN_SUPPORT = 0.5
# Metrical relations between a take's level and its style's (salsa's 3 steps in 4
# beats make 3:4 errors, 125 BPM for 165): a take at one of these ratios, within
# LEVEL_RATIO_TOL, of the style's level is moved to it.
LEVEL_RATIOS = (0.5, 2.0 / 3.0, 0.75, 1.0, 4.0 / 3.0, 1.5, 2.0)
LEVEL_RATIO_TOL = LEVEL_WINDOW
# Takes of one routine (imported as one, or found danced together) share one tempo from
# their pooled periodicity: the best within ROUTINE_CLOSE of the most periodic take's own.
ROUTINE_CLOSE = 0.08


def _normalised(score):
    m = float(np.max(score)) if score is not None and len(score) else 0.0
    return score / m if m > 0 else None


def choose_level(scores: list, anchors=()) -> Optional[float]:
    """The tempo level a group of takes of one style supports best, or None.

    Each take's normalised score (best = 1) supports a level ``H`` by its best
    value within ±``LEVEL_WINDOW`` of ``H``; candidate levels are every take's own
    best times the simple metrical ratios (½, ⅔, 1, 3⁄2, 2). The level with the
    largest total support wins; ties go to the one nearest the prior's centre.
    **The other octave.** When the best level's double or half (the best-supported
    candidate within ±``LEVEL_WINDOW`` of it) is supported within ``OCTAVE_TIE`` of
    it, the group cannot tell the two apart any more than a take alone can, and
    the prior decides as it does for a take: the one nearer its centre wins. (The
    salsa takes support ~165 and ~84 BPM within 6-7 %: which of the two came out
    on top turned on the first second of stillness being analysed or not.)
    ``anchors``: tempi (BPM) of takes of the style already decided (e.g. in the
    library); each supports the levels within the window around it fully.
    """
    norm = [n for n in (_normalised(s) for s in scores) if n is not None]
    anchors = [float(a) for a in anchors]
    if len(norm) + len(anchors) < 2 or not norm:
        return None
    cands = sorted({float(BPM_GRID[int(np.argmax(n))]) * k for n in norm for k in LEVEL_RATIOS} | set(anchors))
    cands = [c for c in cands if MIN_BPM <= c <= MAX_BPM]

    def support(h):
        near = sum(1.0 for a in anchors if abs(np.log(a / h)) <= np.log(1 + LEVEL_WINDOW))
        return near + sum(float(n[best_near(n, h, LEVEL_WINDOW)]) for n in norm)

    sup = {h: round(support(h), 6) for h in cands}

    def rank(h):  # more support first; on a tie, nearer the prior's centre
        return sup[h], -abs(np.log(h / PRIOR_CENTER_BPM))

    best = max(cands, key=rank)
    for k in (0.5, 2.0):
        octave = [h for h in cands if abs(np.log(h / (k * best))) <= np.log(1 + LEVEL_WINDOW)]
        if octave:
            other = max(octave, key=rank)
            if sup[other] >= OCTAVE_TIE * sup[best] and rank(other)[1] > rank(best)[1]:
                return other
    return best


def estimate_tempi(
    motions: list,
    *,
    sources: Optional[list] = None,
    styles: Optional[list] = None,
    routine: Optional[bool] = None,
    positions: Optional[list] = None,
    anchors: Optional[dict] = None,
    partners: Optional[list] = None,
) -> list[MotionTempo]:
    """Tempi of several takes decided together (one import).

    - **One level per style.** Takes with the same ``styles`` key (default: all
      one style) get their tempo at one metrical level (:func:`choose_level`):
      each take's own best within ±``LEVEL_WINDOW`` of it, unless its evidence
      there is below ``LEVEL_MIN_SUPPORT`` of its best (then it keeps its own,
      and its warning says so).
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

    ``anchors``: style key -> tempi of takes of that style decided before (see
    :func:`choose_level`); they are not changed.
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
    styles = list(styles) if styles is not None else [0] * n
    analyses = [analyse_curves(motions[i].world_positions() if positions is None or positions[i] is None
                         else positions[i], float(motions[i].fps)) for i in range(n)]
    out = [estimate_from_curves(a, source=s) for a, s in zip(analyses, sources)]
    for style in dict.fromkeys(styles):
        idx = [i for i in range(n) if styles[i] == style and out[i].score is not None]
        # Only takes with a clear periodicity of their own vote for the level.
        voters = [i for i in idx if out[i].candidates.get("periodicity", 0.0) >= MIN_PERIODICITY]
        level = choose_level([out[i].score for i in voters], (anchors or {}).get(style, ()))
        if level is None:
            continue
        for i in idx:
            if _metrical_ratio(out[i].bpm / level) in (None, 1.0):
                continue  # at the level already, or a tempo of its own (not a level error)
            norm = _normalised(out[i].score)
            j = best_near(norm, level, LEVEL_WINDOW)
            inner = abs(np.log(BPM_GRID[j] / level)) < 0.9 * np.log(1 + LEVEL_WINDOW)
            if norm[j] >= LEVEL_MIN_SUPPORT and inner:  # a peak of its own near the level, not the window's edge
                out[i] = estimate_from_curves(analyses[i], source=sources[i], near=(level, LEVEL_WINDOW))
            else:
                t = out[i]
                t.uncertain = True
                t.warning = tempo_warning(sources[i], t.bpm, msg("tempo.style_level", "the other takes of its style "
                                                             "dance at about {bpm:.0f} BPM", bpm=level))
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


def _metrical_ratio(q: float) -> Optional[float]:
    """The simple metrical ratio (``LEVEL_RATIOS``) nearest ``q`` if within ``LEVEL_RATIO_TOL``
    (1.0 within ``LEVEL_WINDOW``: tempo variation inside one level), else None."""
    if abs(np.log(q)) <= np.log(1 + LEVEL_WINDOW):
        return 1.0
    k = min(LEVEL_RATIOS, key=lambda k: abs(np.log(q / k)))
    return k if abs(np.log(q / k)) <= np.log(1 + LEVEL_RATIO_TOL) else None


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
    shared = float(BPM_GRID[best_near(score, out[lead].bpm, ROUTINE_CLOSE)])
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
