"""Where a take's bars start, and its 4-count segments (SPEC §2).

A take's beats (:mod:`engine.library.motion_tempo`) are counted in bars of four from
its calmest beat phase (``calm_downbeats``; the dancers of one routine count "1" on
the same beat, ``align_downbeats``), and cut into 4-beat segments (``cut_segments``).
"""
from __future__ import annotations

import numpy as np

from engine.library.motion_curves import ACCENT_FPS
from engine.library.motion_tempo import MotionTempo

BEATS_PER_SEGMENT = 4
# Where a take's bars start (:func:`calm_downbeats`): the beat phase, of the four,
# whose beats are calmest (least peak jerk within ±ACCENT_WINDOW_S, seen at
# ACCENT_FPS), unless the first beat is within CALM_MARGIN of it. Segments are cut
# there, so joins fall where the mocap itself does not jerk (05_20 jerks 2.5×
# more on its tracked "1" than mid-bar; cut there, every join looked rough).
ACCENT_WINDOW_S = 1.0 / 6.0
CALM_MARGIN = 0.9
CALM_TIE = 0.05


def align_downbeats(tempi: list, ref=None) -> None:
    """The dancers of one routine count "1" on the same beat: each take's beats
    are shifted by whole beats (see :func:`_start_bars_at`) so that its downbeats
    fall on the bar grid of the take whose beats start first (or of ``ref``, one of
    ``tempi`` left as it is: a take already cut in the library). Without this two
    exports of one take were cut a beat apart, so segment i of one was not segment
    i of the other."""
    counted = [t for t in tempi if len(t.beat_frames) >= 2]
    if len(counted) < 2 or (ref is not None and not any(t is ref for t in counted)):
        return
    if ref is None:
        ref = min(counted, key=lambda t: float(t.beat_frames[0]) / t.fps)  # the take whose beats start first
    rb = np.asarray(ref.beat_frames, dtype=np.float64)
    for t in counted:
        if t is ref:
            continue
        b = np.asarray(t.beat_frames, dtype=np.float64)
        # seconds -> the reference's beat index of this take's first beat, mod 4
        t0 = b[0] / t.fps * ref.fps
        m = int(round((t0 - rb[0]) / (np.median(np.diff(rb))))) % BEATS_PER_SEGMENT
        _start_bars_at(t, (BEATS_PER_SEGMENT - m) % BEATS_PER_SEGMENT)


def _start_bars_at(t: MotionTempo, k: int) -> None:
    """Make beat ``k`` (0-3) of ``t`` a downbeat: ``4 - k`` beats extrapolated one
    period back where the take has room, else the first ``k`` beats dropped."""
    if k == 0:
        return
    b = np.asarray(t.beat_frames, dtype=np.float64)
    period = float(np.median(np.diff(b)))
    m = BEATS_PER_SEGMENT - k
    if b[0] - m * period >= (t.active[0] if t.active else 0):
        t.beat_frames = np.concatenate([b[0] - period * np.arange(m, 0, -1), b])
    else:
        t.beat_frames = b[k:]


def calm_downbeats(tempi: list, analyses: list) -> None:
    """Start the bars of these takes (one bar grid: one take, or the dancers of one
    routine after :func:`align_downbeats`) on their calmest beat phase: the phase
    whose beats have the least peak jerk (``TakeCurves.accent`` within
    ±``ACCENT_WINDOW_S``), over all the takes; of phases within ``CALM_TIE`` of the
    calmest the first, and the first beat kept unless that phase is below ``CALM_MARGIN``
    of it (near ties must not flip between frame rates)."""
    cost = np.zeros(BEATS_PER_SEGMENT)
    w = int(round(ACCENT_WINDOW_S * ACCENT_FPS))
    for t, an in zip(tempi, analyses):
        b = np.asarray(t.beat_frames, dtype=np.float64)
        if len(b) < 2 * BEATS_PER_SEGMENT or an.accent is None or len(an.accent) == 0:
            return
        a = np.round(b / an.fps * ACCENT_FPS).astype(int)
        peaks = np.array([an.accent[max(0, c - w):max(1, c + w + 1)].max() if c - w < len(an.accent) else 0.0
                          for c in a])
        for k in range(BEATS_PER_SEGMENT):
            cost[k] += peaks[k::BEATS_PER_SEGMENT].mean() / max(peaks.mean(), 1e-12)
    # The first phase within CALM_TIE of the calmest: two phases about as calm must not
    # flip between frame rates (the beats' few-ms differences move the peaks a little).
    k = next(k for k in range(BEATS_PER_SEGMENT) if cost[k] <= cost.min() * (1 + CALM_TIE))
    if k and cost[k] < CALM_MARGIN * cost[0]:
        for t in tempi:
            _start_bars_at(t, k)


def cut_segments(tempo: MotionTempo) -> list[tuple[int, int, np.ndarray]]:
    """4-beat segments ``(start_frame, end_frame, beat_frames (5,))``.

    ``end_frame`` is exclusive and equals the next segment's ``start_frame``
    (segments of a take tile it). ``beat_frames`` are take frame positions;
    the first and last (the segment's downbeat and the next one's) are the
    integer frames ``start_frame`` and ``end_frame``, the three inner beats
    stay fractional. Beats left over at the end of a take (fewer than 4) are
    not a segment.
    """
    b = np.asarray(tempo.beat_frames, dtype=np.float64)
    out = []
    for k in range((len(b) - 1) // BEATS_PER_SEGMENT):
        beats = b[k * BEATS_PER_SEGMENT : (k + 1) * BEATS_PER_SEGMENT + 1].copy()
        a, e = int(round(beats[0])), int(round(beats[-1]))
        e = min(e, tempo.n_frames)
        if e - a < 2:
            continue
        beats[0], beats[-1] = a, e
        out.append((a, e, beats))
    return out
