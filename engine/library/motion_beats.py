"""A take's beats at a known period: the beat sequence that collects most of its minima envelope.

On an envelope with an impulse at every minimum of the α-weighted speed (as tall
as the minimum is deep; :func:`engine.library.motion_curves.active_envelope`), the
beat sequence that collects most envelope less a cost for every interval off the
period (dynamic programming, ``track_beats``); each beat is then placed on its own
minimum. The dancers of one routine count one sequence (``routine_sequence``).
The period itself comes from :mod:`engine.library.motion_tempo`.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from engine.library.motion_curves import ENV_RATE, IMPULSE_SIGMA_S, active_envelope


# The beat tracker (:func:`track_beats`): an interval r periods long costs
# BEAT_TIGHTNESS · ln(r)² against the envelope scaled to a tallest minimum of 1, so a
# minimum half as deep as the take's deepest pulls a beat up to 17 % off the period
# (about the ±15 % the tracker searched beat by beat before), a full one 25 %, a
# fifth of one 10 %. BEAT_FLOOR: the least envelope (same scale) that holds a beat.
BEAT_TIGHTNESS = 20.0
BEAT_FLOOR = 0.05


def track_beats(env: np.ndarray, period: float, path: Optional[np.ndarray] = None) -> np.ndarray:
    """Beat positions (envelope samples) at a known period: the whole sequence that
    collects most envelope, less ``BEAT_TIGHTNESS · ln(interval / period)²`` for every
    interval (dynamic programming, as Ellis 2007 tracks music beats; :func:`_beat_sequence`),
    each beat then on its own minimum (:func:`_place_beats`). ``path``: the sequence
    decided already (a routine's, on its dancers' pooled envelope).

    The sequence is chosen as a whole, so a stretch where the minima come early or
    late, or not at all, costs a few off-period intervals and the beats are back on
    the minima after it. Beat by beat (each snapped to the strongest minimum within
    ±15 % of its prediction), one weak bump taken or missed left every later beat
    coasting a third of a beat off the minima (60_07 from 11.5 s on), and which one
    it was turned on the frame rate the take came at.
    """
    if len(env) == 0 or period <= 0 or float(env.max()) <= 0:
        return np.zeros(0)
    return _place_beats(env, _beat_sequence(env, period) if path is None else path, period)


def _beat_sequence(env: np.ndarray, period: float) -> np.ndarray:
    """The best beat sequence (envelope sample indices) of :func:`track_beats`."""
    n = len(env)
    e = env / float(env.max())
    gaps = np.arange(max(1, int(np.floor(0.5 * period))), int(np.ceil(2.0 * period)) + 1)
    penalty = BEAT_TIGHTNESS * np.log(gaps / period) ** 2
    score = e.copy()  # best total of a sequence whose last beat is at t
    back = np.full(n, -1)  # the beat before it (-1: t is the first beat)
    # A beat's predecessor lies at least gaps[0] samples before it, so each block of
    # gaps[0] samples depends only on the scores before the block.
    step = int(gaps[0])
    for t0 in range(step, n, step):
        t = np.arange(t0, min(n, t0 + step))
        tau = t[:, None] - gaps[None, :]
        cand = np.where(tau >= 0, score[np.maximum(tau, 0)] - penalty[None, :], -np.inf)
        j = np.argmax(cand, axis=1)
        score[t] = e[t] + cand[np.arange(len(t)), j]
        back[t] = tau[np.arange(len(t)), j]
    last = max(0, int(np.floor(n - 1 - period)))
    t = last + int(np.argmax(score[last:]))  # the best sequence ends within the last period
    path = []
    while t >= 0:
        path.append(t)
        t = int(back[t])
    return np.asarray(path[::-1], dtype=int)


def _place_beats(env: np.ndarray, path: np.ndarray, period: float) -> np.ndarray:
    """Beats (envelope samples) of a sequence ``path``: the sequence says which minimum
    each beat is, and the beat is then that minimum's own time (the peak of its impulse
    within an impulse's width; parabolic), not the compromise with the period. A beat
    with no peak above ``BEAT_FLOOR`` there is not held (the grid run on through a held
    pose) and stays where the sequence put it."""
    n = len(env)
    e = env / float(env.max())
    reach = max(1, int(round(IMPULSE_SIGMA_S * ENV_RATE)))
    beats, held = [], []
    for b in path:
        b = int(b)
        lo, hi = max(1, b - reach), min(n - 2, b + reach)
        x, h = float(b), False
        if hi >= lo:
            k = np.arange(lo, hi + 1)
            peaks = k[(e[k] > BEAT_FLOOR) & (e[k] >= e[k - 1]) & (e[k] >= e[k + 1])]
            if len(peaks):
                c = int(peaks[np.argmax(e[peaks])])
                h, x = True, float(c)
                den = e[c - 1] - 2.0 * e[c] + e[c + 1]
                if den < 0:
                    x += float(np.clip(0.5 * (e[c - 1] - e[c + 1]) / den, -0.5, 0.5))
        beats.append(x)
        held.append(h)
    # A beat within half a period of either end of the envelope that no minimum
    # holds is only the grid run on to the edge: whether it exists depends on the
    # frame the take happens to end on (a resampled copy ends a frame earlier or
    # later), so it is dropped and the same take at any frame rate gives the same
    # beats and segments.
    a, z = 0, len(beats)
    while z > a and not held[z - 1] and beats[z - 1] > n - 1 - 0.5 * period:
        z -= 1
    while a < z and not held[a] and beats[a] < 0.5 * period:
        a += 1
    return np.asarray(beats[a:z])


def routine_sequence(analyses: list, bpm: float, weights=None, offsets=None) -> Optional[np.ndarray]:
    """One beat sequence for the dancers of one routine: :func:`_beat_sequence` on their
    envelopes pooled on one clock (each scaled to its own deepest minimum, averaged with
    ``weights``, default equal: a calm dancer's jitter-made minima weigh less), so they count
    the same beats; each dancer's beats are then placed on its own minima. Times in s from
    the takes' first frame; with ``offsets``, on the clock where take i's time t is
    ``t + offsets[i]`` (the files of a trimmed capture start at other instants). Decided take by take, two exports of one capture
    (05_20) took different paths through a stretch of weak, irregular minima and their
    first bars began 19 frames apart."""
    w = np.ones(len(analyses)) if weights is None else np.asarray(weights, dtype=np.float64)
    shifts = np.zeros(len(analyses)) if offsets is None else np.asarray(offsets, dtype=np.float64)
    envs = [(active_envelope(an), wi, d) for an, wi, d in zip(analyses, w, shifts)]
    w = np.array([wi for (e, _), wi, _ in envs if e is not None and float(e.max()) > 0])
    envs = [(e, o + d) for (e, o), _, d in envs if e is not None and float(e.max()) > 0]
    if not envs:
        return None
    origin = min(o for _, o in envs)
    end = max(o + (len(e) - 1) / ENV_RATE for e, o in envs)
    t = origin + np.arange(int(np.floor((end - origin) * ENV_RATE + 1e-9)) + 1) / ENV_RATE
    on_clock = [np.interp(t, o + np.arange(len(e)) / ENV_RATE, e / float(e.max()), left=0.0, right=0.0)
                for e, o in envs]
    period = 60.0 / bpm * ENV_RATE
    # Only dancers captured together: a minimum of one must be a minimum of the others
    # within two impulse widths (the salsa pairs lag 10-30 ms), else (takes of one routine
    # captured apart, or one dancer a fraction of a beat behind) each keeps its own sequence.
    reach = int(round(2 * IMPULSE_SIGMA_S * ENV_RATE))
    if any(abs(_best_lag(on_clock[0], e, int(0.5 * period))) > reach for e in on_clock[1:]):
        return None
    pooled = np.average(on_clock, axis=0, weights=w) if w.sum() > 0 else np.mean(on_clock, axis=0)
    return origin + _beat_sequence(pooled, period) / ENV_RATE


def _best_lag(a: np.ndarray, b: np.ndarray, max_lag: int) -> int:
    """The shift (samples, within ±``max_lag``) of ``b`` that best matches ``a`` (cross-correlation)."""
    n = len(a)
    lags = np.arange(-max_lag, max_lag + 1)
    cc = [float(np.dot(a[max(0, k):n + min(0, k)], b[max(0, -k):n - max(0, k)])) for k in lags]
    return int(lags[int(np.argmax(cc))])
